#include "flyshift/hal/memory_bus.hpp"

namespace flyshift::hal {

MemoryBus::~MemoryBus() {
  for (MemoryBusNode* node = first_; node != nullptr;) {
    MemoryBusNode* next = node->next_;
    node->bus_ = nullptr;
    node->next_ = nullptr;
    node = next;
  }
}

void MemoryBus::inject_error_frame(const CanFrame& frame) {
  CanFrame error_frame = frame;
  error_frame.set(CanFlag::kError);
  deliver(error_frame, nullptr);
}

std::size_t MemoryBus::node_count() const {
  std::size_t count = 0;
  for (const MemoryBusNode* node = first_; node != nullptr; node = node->next_)
    ++count;
  return count;
}

void MemoryBus::attach(MemoryBusNode& node) {
  node.next_ = nullptr;
  if (last_ == nullptr) {
    first_ = &node;
  } else {
    last_->next_ = &node;
  }
  last_ = &node;
}

void MemoryBus::detach(MemoryBusNode& node) {
  MemoryBusNode* previous = nullptr;
  for (MemoryBusNode* current = first_; current != nullptr; current = current->next_) {
    if (current == &node) {
      (previous == nullptr ? first_ : previous->next_) = current->next_;
      if (last_ == current) last_ = previous;
      current->next_ = nullptr;
      return;
    }
    previous = current;
  }
}

void MemoryBus::deliver(const CanFrame& frame, const MemoryBusNode* sender) {
  CanFrame stamped = frame;
  if (clock_ != nullptr) stamped.timestamp_ns = clock_->now_ns();
  for (MemoryBusNode* node = first_; node != nullptr; node = node->next_) {
    if (node != sender) node->accept(stamped);
  }
}

MemoryBusNode::MemoryBusNode(MemoryBus& bus, std::span<CanFrame> rx_queue_storage)
    : bus_(&bus), queue_(rx_queue_storage) {
  bus.attach(*this);
}

MemoryBusNode::~MemoryBusNode() {
  if (bus_ != nullptr) bus_->detach(*this);
}

SendStatus MemoryBusNode::send(const CanFrame& frame) {
  if (frame.check() != CanFrameError::kOk) return SendStatus::kInvalidFrame;
  if (bus_ == nullptr) return SendStatus::kIoError;
  if (frame.is_fd() && !bus_->fd_enabled()) return SendStatus::kFdNotSupported;
  if (tracker_.state() == BusState::kBusOff) return SendStatus::kBusOff;
  ++counters_.tx_frames;
  bus_->deliver(frame, this);
  return SendStatus::kSent;
}

ReceiveStatus MemoryBusNode::receive(CanFrame& frame) {
  if (queued_ == 0) return ReceiveStatus::kEmpty;
  frame = queue_[head_];
  head_ = head_ + 1 == queue_.size() ? 0 : head_ + 1;
  --queued_;
  ++counters_.rx_frames;
  return ReceiveStatus::kReceived;
}

FilterStatus MemoryBusNode::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > kMaxCanFilters) return FilterStatus::kTooManyFilters;
  for (std::size_t i = 0; i < filters.size(); ++i)
    filters_[i] = filters[i];
  filter_count_ = filters.size();
  return FilterStatus::kOk;
}

BusCounters MemoryBusNode::counters() const {
  BusCounters counters = counters_;
  counters.error_frames = tracker_.error_frames();
  counters.controller_overruns = tracker_.controller_overruns();
  counters.bus_off_events = tracker_.bus_off_events();
  counters.restarts = tracker_.restarts();
  return counters;
}

bool MemoryBusNode::supports_fd() const {
  return bus_ != nullptr && bus_->fd_enabled();
}

void MemoryBusNode::accept(const CanFrame& frame) {
  // The state follows error frames as they arrive, even when the queue is full, so that
  // a flood of data cannot hide a bus-off.
  tracker_.apply(frame);
  if (!passes_filters(std::span<const CanFilter>(filters_.data(), filter_count_), frame)) return;
  if (queued_ == queue_.size()) {
    ++counters_.rx_dropped;
    return;
  }
  std::size_t tail = head_ + queued_;
  if (tail >= queue_.size()) tail -= queue_.size();
  queue_[tail] = frame;
  ++queued_;
}

}  // namespace flyshift::hal
