#include "flyshift/replay/replayer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "flyshift/dbc/signal_codec.hpp"
#include "flyshift/tcu_linux/tcu_port.hpp"

namespace flyshift::replay {

namespace {

std::string seconds_text(std::int64_t ns) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.6f", static_cast<double>(ns) * 1e-9);
  return text.data();
}

const dbc::Signal* alive_counter_of(const dbc::Message& message) {
  for (const dbc::Signal& signal : message.signals) {
    if (is_alive_counter(signal)) return &signal;
  }
  return nullptr;
}

// The frames of `pending` up to the first one stamped after `limit_ns` (or at/after it when
// `inclusive` is false) move to the end of `out`.
template <typename Item, typename Out, typename Stamp>
void take_until(std::vector<Item>& pending, std::int64_t limit_ns, bool inclusive, Out& out,
                Stamp stamp_of) {
  std::size_t n = 0;
  while (n < pending.size()) {
    const std::int64_t t = stamp_of(pending[n]);
    if (inclusive ? t > limit_ns : t >= limit_ns) break;
    ++n;
  }
  out.insert(out.end(), pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
  pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
}

}  // namespace

Replayer::Replayer(const dbc::Database& database, const ReplayConfig& config)
    : database_(database), config_(config), comparator_(config.compare, config.tolerance_lsb) {
  check_ = tcu_.configure(config_.calibration);
  period_ns_ = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::llround(config_.calibration.step_s * 1e9)));
  tx_index_.fill(-1);
  for (const dbc::Message& message : database_.messages) {
    if (message.transmitter != "TCU" || message.is_extended || message.id > hal::kStandardIdMask) {
      continue;
    }
    tx_index_[message.id] = static_cast<std::int16_t>(tx_.size());
    TxSlot slot;
    slot.message = &message;
    slot.report_index = report_.messages.size();
    tx_.push_back(slot);
    MessageReport entry;
    entry.name = message.name;
    entry.id = message.id;
    report_.messages.push_back(entry);
  }
  pending_inputs_.reserve(1024);
  step_inputs_.reserve(1024);
  pending_recorded_.reserve(64);
  step_recorded_.reserve(64);
}

Replayer::TxSlot* Replayer::tx_slot(const hal::CanFrame& frame) {
  if (frame.is_extended() || frame.is_error() || frame.is_fd() || frame.id > hal::kStandardIdMask) {
    return nullptr;
  }
  const std::int16_t index = tx_index_[frame.id];
  return index < 0 ? nullptr : &tx_[static_cast<std::size_t>(index)];
}

bool Replayer::in_window(std::int64_t now_ns) const {
  const std::int64_t relative = now_ns - first_ns_;
  return relative >= config_.window_from_ns &&
         (!config_.window_to_ns || relative <= *config_.window_to_ns);
}

bool Replayer::feed(const hal::CanFrame& frame, std::uint64_t line_number) {
  if (ended_) return false;
  std::int64_t t = frame.timestamp_ns;
  if (!started_) {
    started_ = true;
    first_ns_ = t;
    last_ns_ = t;
    next_step_ns_ = t + config_.tcu_start_ns;
    report_.log_start_ns = t;
  }
  if (t < last_ns_) {
    ++report_.out_of_order;  // taken as at the time of the frame before it
    t = last_ns_;
  } else if (t - last_ns_ > config_.max_gap_ns) {
    report_.not_validatable = "line " + std::to_string(line_number) + ": the log's time jumps " +
                              seconds_text(t - last_ns_) +
                              " s forward: not one continuous recording";
    ended_ = true;
    return false;
  }
  if (config_.window_to_ns && t - first_ns_ >= *config_.window_to_ns + period_ns_) {
    ended_ = true;  // the window's last step has all its frames
    return false;
  }
  last_ns_ = t;
  ++report_.frames;
  run_steps_before(t);
  if (frame.is_error()) {
    ++report_.error_frames;
    return true;
  }
  if (tcu_linux::is_hil_frame(frame)) {
    ++report_.hil_frames;
    return true;
  }
  const bool before_start = t < first_ns_ + config_.tcu_start_ns;
  if (const TxSlot* slot = tx_slot(frame); slot != nullptr) {
    ++report_.tcu_frames;
    if (before_start) {
      ++report_.before_tcu_start;
      return true;
    }
    Recorded recorded{frame, line_number, static_cast<std::size_t>(slot - tx_.data())};
    recorded.frame.timestamp_ns = t;
    pending_recorded_.push_back(recorded);
    return true;
  }
  if (before_start) {
    ++report_.before_tcu_start;
    return true;
  }
  ++report_.input_frames;
  pending_inputs_.push_back(frame);
  pending_inputs_.back().timestamp_ns = t;
  return true;
}

void Replayer::run_steps_before(std::int64_t timestamp_ns) {
  // Step T is complete once a frame at T + period or later arrives: its inputs are stamped
  // up to T, its outputs before T + period.
  while (timestamp_ns >= next_step_ns_ + period_ns_) {
    run_step(next_step_ns_);
    next_step_ns_ += period_ns_;
  }
}

void Replayer::run_step(std::int64_t now_ns) {
  step_inputs_.clear();
  take_until(pending_inputs_, now_ns, true, step_inputs_,
             [](const hal::CanFrame& f) { return f.timestamp_ns; });
  for (hal::CanFrame& frame : step_inputs_)
    frame.timestamp_ns = now_ns;  // as TcuPort does
  step_records_.clear();
  take_until(pending_recorded_, now_ns + period_ns_, false, step_records_,
             [](const Recorded& r) { return r.frame.timestamp_ns; });
  const std::size_t n = tcu_.step(now_ns, step_inputs_, replayed_);
  ++report_.steps;
  const std::span<const hal::CanFrame> replayed(replayed_.data(), n);
  if (in_window(now_ns)) {
    ++report_.compared_steps;
    compare(now_ns, replayed);
  }
  if (sink_) {
    step_recorded_.clear();
    for (const Recorded& r : step_records_)
      step_recorded_.push_back(r.frame);
    sink_({now_ns, step_inputs_, step_recorded_, replayed, &tcu_.diagnostics()});
  }
}

void Replayer::check_start(TxSlot& slot, const Recorded& recorded) {
  slot.seen_recorded = true;
  slot.first_recorded_ns = recorded.frame.timestamp_ns;
  if (!report_.not_validatable.empty()) return;
  const dbc::Signal* counter = alive_counter_of(*slot.message);
  if (counter == nullptr || recorded.frame.length < slot.message->length_bytes) return;
  const std::uint64_t value = dbc::extract_raw_bits(recorded.frame.payload(), *counter);
  if (value == 0) return;
  report_.not_validatable =
      "line " + std::to_string(recorded.line_number) +
      ": the log begins with the TCU already running: its first " + slot.message->name +
      " (t = " + seconds_text(recorded.frame.timestamp_ns - first_ns_) +
      " s) carries alive counter " + std::to_string(value) +
      ", where a TCU that starts sends 0. Its state before the log (observer, supervision, "
      "sequencer) is not in the log, so its frames cannot be reproduced: record from the TCU's "
      "start";
}

void Replayer::diverge(TxSlot& slot, Divergence divergence) {
  ++report_.divergence_count;
  MessageReport& entry = report_.messages[slot.report_index];
  if (!entry.first) entry.first = divergence;
  if (!report_.first_divergence) report_.first_divergence = divergence;
  if (report_.divergences.size() < kMaxKeptDivergences) {
    report_.divergences.push_back(std::move(divergence));
  }
}

void Replayer::compare(std::int64_t now_ns, std::span<const hal::CanFrame> replayed) {
  for (const Recorded& r : step_records_) {
    TxSlot& slot = tx_[r.slot];
    if (!slot.seen_recorded) check_start(slot, r);
  }
  for (const hal::CanFrame& frame : replayed) {
    TxSlot* slot = tx_slot(frame);
    if (slot != nullptr && !slot->seen_replayed) {
      slot->seen_replayed = true;
      slot->first_replayed_ns = now_ns;
    }
  }
  // The first frames of a message, recorded and replayed, must come in the same step.
  for (TxSlot& slot : tx_) {
    if (!report_.not_validatable.empty()) break;
    if (!slot.seen_recorded || !slot.seen_replayed) continue;
    const std::int64_t offset = slot.first_recorded_ns - slot.first_replayed_ns;
    if (offset >= 0 && offset < period_ns_) continue;
    report_.not_validatable =
        "the recorded TCU and the replay are not aligned: the first " + slot.message->name +
        " was recorded at t = " + seconds_text(slot.first_recorded_ns - first_ns_) +
        " s and replayed at t = " + seconds_text(slot.first_replayed_ns - first_ns_) +
        " s; the recorded TCU's first step was about " +
        seconds_text(config_.tcu_start_ns + offset) +
        " s after the log's first frame (try --tcu-start with that)";
  }
  if (!report_.not_validatable.empty()) return;

  std::array<bool, 64> used{};
  const std::size_t recorded_count = std::min<std::size_t>(step_records_.size(), used.size());
  for (const hal::CanFrame& got : replayed) {
    TxSlot* slot = tx_slot(got);
    if (slot == nullptr) continue;
    MessageReport& entry = report_.messages[slot->report_index];
    ++entry.replayed;
    std::size_t match = recorded_count;
    for (std::size_t k = 0; k < recorded_count; ++k) {
      if (!used[k] && step_records_[k].frame.id == got.id) {
        match = k;
        break;
      }
    }
    if (match == recorded_count) {
      ++entry.not_recorded;
      diverge(*slot, {now_ns - first_ns_, 0, entry.name, "(frame)", "no frame in the log",
                      payload_hex(got)});
      continue;
    }
    used[match] = true;
    const Recorded& expected = step_records_[match];
    FrameDifference difference;
    if (comparator_.matches(*slot->message, expected.frame, got, difference)) {
      ++entry.matched;
    } else {
      ++entry.differing;
      diverge(*slot, {now_ns - first_ns_, expected.line_number, entry.name, difference.signal,
                      difference.expected, difference.got});
    }
  }
  for (std::size_t k = 0; k < step_records_.size(); ++k) {
    const Recorded& r = step_records_[k];
    TxSlot& slot = tx_[r.slot];
    MessageReport& entry = report_.messages[slot.report_index];
    ++entry.recorded;
    if (k < used.size() && used[k]) continue;
    ++entry.not_replayed;
    diverge(slot, {now_ns - first_ns_, r.line_number, entry.name, "(frame)", payload_hex(r.frame),
                   "no frame from the replay"});
  }
}

void Replayer::finish() {
  if (!started_) {
    report_.not_validatable = "the log has no CAN frames";
    return;
  }
  std::int64_t end_ns = last_ns_;
  if (config_.window_to_ns) end_ns = std::min(end_ns, first_ns_ + *config_.window_to_ns);
  if (report_.not_validatable.empty() || !ended_) {
    while (next_step_ns_ <= end_ns) {
      run_step(next_step_ns_);
      next_step_ns_ += period_ns_;
    }
  }
  report_.duration_ns = last_ns_ - first_ns_;
  if (report_.not_validatable.empty() && report_.tcu_frames == 0) {
    std::string names;
    for (const TxSlot& slot : tx_) {
      if (!names.empty()) names += ", ";
      names += slot.message->name;
    }
    report_.not_validatable =
        "the log has no frame the TCU sends (" + names + "): nothing to compare";
  }
}

}  // namespace flyshift::replay
