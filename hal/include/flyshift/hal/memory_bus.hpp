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

}  // namespace flyshift::hal
