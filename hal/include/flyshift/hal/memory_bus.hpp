// MemoryBus: an in-process CAN bus for unit tests and SIL, with the CanBus contract of the
// real thing (see can_bus.hpp): a frame one node sends reaches every other attached node
// whose filters pass it, never the sender; each node has a fixed-capacity receive queue and
// counts what overflows it as rx_dropped, as a SocketCAN socket does with SO_RXQ_OVFL.
//
// Deterministic: nodes receive in the order they were attached, time comes from the Clock
// given to the bus (a SimulatedClock in SIL) or, without one, from the sender's frame.
// Allocation-free: the bus links its nodes intrusively, each node's queue is storage the
// caller provides (StaticMemoryBusNode<N> carries its own). Firmware-clean. Not thread-safe:
// SIL drives it from one thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_bus.hpp"
#include "flyshift/hal/can_filter.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/hal/clock.hpp"

namespace flyshift::hal {

class MemoryBusNode;

class MemoryBus {
 public:
  // `clock` (may be null) stamps every delivered frame; it must outlive the bus.
  // `fd_enabled` false makes the bus classic-only: FD frames are refused at send().
  explicit MemoryBus(const Clock* clock = nullptr, bool fd_enabled = true)
      : clock_(clock), fd_enabled_(fd_enabled) {}
  MemoryBus(const MemoryBus&) = delete;
  MemoryBus& operator=(const MemoryBus&) = delete;
  MemoryBus(MemoryBus&&) = delete;
  MemoryBus& operator=(MemoryBus&&) = delete;
  ~MemoryBus();  // detaches the nodes still attached; they then refuse to send

  // Reports an error frame to every node, as a controller would (tests of bus-state
  // handling: warning, passive, bus-off, restart).
  void inject_error_frame(const CanFrame& frame);

  [[nodiscard]] bool fd_enabled() const { return fd_enabled_; }
  [[nodiscard]] std::size_t node_count() const;

 private:
  friend class MemoryBusNode;
  void attach(MemoryBusNode& node);
  void detach(MemoryBusNode& node);
  void deliver(const CanFrame& frame, const MemoryBusNode* sender);

  const Clock* clock_;
  bool fd_enabled_;
  MemoryBusNode* first_ = nullptr;
  MemoryBusNode* last_ = nullptr;
};

class MemoryBusNode : public CanBus {
 public:
  // Attaches to `bus`. `rx_queue_storage` is the receive queue (its size is the capacity,
  // at least 1); it must outlive the node.
  MemoryBusNode(MemoryBus& bus, std::span<CanFrame> rx_queue_storage);
  MemoryBusNode(const MemoryBusNode&) = delete;
  MemoryBusNode& operator=(const MemoryBusNode&) = delete;
  MemoryBusNode(MemoryBusNode&&) = delete;
  MemoryBusNode& operator=(MemoryBusNode&&) = delete;
  ~MemoryBusNode() override;

  SendStatus send(const CanFrame& frame) override;
  ReceiveStatus receive(CanFrame& frame) override;
  FilterStatus set_filters(std::span<const CanFilter> filters) override;
  [[nodiscard]] BusState state() const override { return tracker_.state(); }
  [[nodiscard]] BusCounters counters() const override;
  [[nodiscard]] bool supports_fd() const override;

  // This node's own controller reports an error frame (its bus-off, warning, restart), as
  // opposed to MemoryBus::inject_error_frame, which every node sees. While this node is
  // bus-off it takes no part in the bus: it neither sends nor receives data frames.
  void report_controller_error(const CanFrame& frame);

  [[nodiscard]] std::size_t pending() const { return queued_; }
  [[nodiscard]] std::size_t capacity() const { return queue_.size(); }

 private:
  friend class MemoryBus;
  void accept(const CanFrame& frame);  // called by the bus for each delivered frame

  MemoryBus* bus_;
  MemoryBusNode* next_ = nullptr;
  std::span<CanFrame> queue_;
  std::size_t head_ = 0;
  std::size_t queued_ = 0;
  std::array<CanFilter, kMaxCanFilters> filters_{};
  std::size_t filter_count_ = 1;  // filters_[0] is the default accept-all (mask 0)
  BusStateTracker tracker_;
  BusCounters counters_;
};

namespace detail {
// Base-from-member: the queue storage must exist before MemoryBusNode gets a span of it.
template <std::size_t kCapacity>
struct RxQueueStorage {
  std::array<CanFrame, kCapacity> rx_queue_storage{};
};
}  // namespace detail

// A MemoryBusNode that owns a receive queue of kRxQueueCapacity frames.
template <std::size_t kRxQueueCapacity>
class StaticMemoryBusNode : private detail::RxQueueStorage<kRxQueueCapacity>, public MemoryBusNode {
  static_assert(kRxQueueCapacity > 0, "a node needs room for at least one frame");

 public:
  explicit StaticMemoryBusNode(MemoryBus& bus) : MemoryBusNode(bus, this->rx_queue_storage) {}
};

// Out of the class bodies because MemoryBus and MemoryBusNode use each other. Inline, not
// in a .cpp: every user compiles these with its own flags, so firmware gets them with
// -fno-rtti and host tests with RTTI, without mixing the two in one vtable.

inline MemoryBus::~MemoryBus() {
  for (MemoryBusNode* node = first_; node != nullptr;) {
    MemoryBusNode* next = node->next_;
    node->bus_ = nullptr;
    node->next_ = nullptr;
    node = next;
  }
}

inline void MemoryBus::inject_error_frame(const CanFrame& frame) {
  CanFrame error_frame = frame;
  error_frame.set(CanFlag::kError);
  deliver(error_frame, nullptr);
}

inline std::size_t MemoryBus::node_count() const {
  std::size_t count = 0;
  for (const MemoryBusNode* node = first_; node != nullptr; node = node->next_) {
    ++count;
  }
  return count;
}

inline void MemoryBus::attach(MemoryBusNode& node) {
  node.next_ = nullptr;
  if (last_ == nullptr) {
    first_ = &node;
  } else {
    last_->next_ = &node;
  }
  last_ = &node;
}

inline void MemoryBus::detach(MemoryBusNode& node) {
  MemoryBusNode* previous = nullptr;
  for (MemoryBusNode* current = first_; current != nullptr; current = current->next_) {
    if (current == &node) {
      (previous == nullptr ? first_ : previous->next_) = current->next_;
      if (last_ == current) {
        last_ = previous;
      }
      current->next_ = nullptr;
      return;
    }
    previous = current;
  }
}

inline void MemoryBus::deliver(const CanFrame& frame, const MemoryBusNode* sender) {
  CanFrame stamped = frame;
  if (clock_ != nullptr) {
    stamped.timestamp_ns = clock_->now_ns();
  }
  for (MemoryBusNode* node = first_; node != nullptr; node = node->next_) {
    if (node != sender) {
      node->accept(stamped);
    }
  }
}

inline MemoryBusNode::MemoryBusNode(MemoryBus& bus, std::span<CanFrame> rx_queue_storage)
    : bus_(&bus), queue_(rx_queue_storage) {
  bus.attach(*this);
}

inline MemoryBusNode::~MemoryBusNode() {
  if (bus_ != nullptr) {
    bus_->detach(*this);
  }
}

inline SendStatus MemoryBusNode::send(const CanFrame& frame) {
  if (frame.check() != CanFrameError::kOk) {
    return SendStatus::kInvalidFrame;
  }
  if (bus_ == nullptr) {
    return SendStatus::kIoError;
  }
  if (frame.is_fd() && !bus_->fd_enabled()) {
    return SendStatus::kFdNotSupported;
  }
  if (tracker_.state() == BusState::kBusOff) {
    return SendStatus::kBusOff;
  }
  ++counters_.tx_frames;
  bus_->deliver(frame, this);
  return SendStatus::kSent;
}

inline ReceiveStatus MemoryBusNode::receive(CanFrame& frame) {
  if (queued_ == 0) {
    return ReceiveStatus::kEmpty;
  }
  frame = queue_[head_];
  head_ = head_ + 1 == queue_.size() ? 0 : head_ + 1;
  --queued_;
  ++counters_.rx_frames;
  return ReceiveStatus::kReceived;
}

inline FilterStatus MemoryBusNode::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > kMaxCanFilters) {
    return FilterStatus::kTooManyFilters;
  }
  for (std::size_t i = 0; i < filters.size(); ++i) {
    filters_[i] = filters[i];
  }
  filter_count_ = filters.size();
  return FilterStatus::kOk;
}

inline BusCounters MemoryBusNode::counters() const {
  BusCounters counters = counters_;
  counters.error_frames = tracker_.error_frames();
  counters.controller_overruns = tracker_.controller_overruns();
  counters.bus_off_events = tracker_.bus_off_events();
  counters.restarts = tracker_.restarts();
  return counters;
}

inline bool MemoryBusNode::supports_fd() const {
  return bus_ != nullptr && bus_->fd_enabled();
}

inline void MemoryBusNode::report_controller_error(const CanFrame& frame) {
  CanFrame error_frame = frame;
  error_frame.set(CanFlag::kError);
  if (bus_ != nullptr && bus_->clock_ != nullptr) error_frame.timestamp_ns = bus_->clock_->now_ns();
  accept(error_frame);
}

inline void MemoryBusNode::accept(const CanFrame& frame) {
  // The state follows error frames as they arrive, even when the queue is full, so that
  // a flood of data cannot hide a bus-off.
  tracker_.apply(frame);
  if (!frame.is_error() && tracker_.state() == BusState::kBusOff) return;  // off the bus
  if (!passes_filters(std::span<const CanFilter>(filters_.data(), filter_count_), frame)) {
    return;
  }
  if (queued_ == queue_.size()) {
    ++counters_.rx_dropped;
    return;
  }
  std::size_t tail = head_ + queued_;
  if (tail >= queue_.size()) {
    tail -= queue_.size();
  }
  queue_[tail] = frame;
  ++queued_;
}

}  // namespace flyshift::hal
