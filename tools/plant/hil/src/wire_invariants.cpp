#include "flyshift/plant/hil/wire_invariants.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <utility>

#include "flyshift/can/flyshift.hpp"

namespace flyshift::plant::hil {

namespace {

// The order sim::SafetyInvariants judges modes by: Init satisfies every rule.
int severity(int mode) {
  return mode == 0 ? 10 : mode - 1;
}

constexpr std::int64_t kStepToleranceNs = 1'000'000;  // the rule's "plus one step"

template <typename Message>
std::pair<std::uint32_t, std::int64_t> tx() {
  return {Message::kFrameId, static_cast<std::int64_t>(Message::kCycleTime_ms) * 1'000'000};
}

}  // namespace

void WireInvariants::step(std::int64_t now_ns, std::span<const hal::CanFrame> delivered,
                          std::span<const hal::CanFrame> tcu_frames,
                          const model::PlantOutput& plant, bool status_seen, int reported_mode) {
  for (const hal::CanFrame& frame : delivered) {
    if (frame.id != can::CLU_ClutchStatus::kFrameId || frame.is_extended()) continue;
    if (!can::CLU_ClutchStatus::e2e_crc_ok(frame.payload())) continue;
    can::CLU_ClutchStatus::Physical<double> m{};
    if (can::CLU_ClutchStatus::unpack(frame.payload(), m).frame_done()) {
      reported_clutch_nm_ = m.ClutchCapacityMeasured_Nm;
    }
  }
  Pending entry;
  if (!spare_.empty()) {
    entry = std::move(spare_.back());
    spare_.pop_back();
  }
  entry.now_ns = now_ns;
  entry.delivered.assign(delivered.begin(), delivered.end());
  entry.sent.assign(tcu_frames.begin(), tcu_frames.end());
  if (!judge_tx_timing_) stand_in_for_late_messages(now_ns, entry.sent);
  entry.plant = plant;
  entry.reported_clutch_nm = reported_clutch_nm_;
  pending_.push_back(std::move(entry));
  if (status_seen) {
    const int mode = severity(last_mode_) > severity(reported_mode) ? last_mode_ : reported_mode;
    last_mode_ = reported_mode;
    flush(mode);
  }
}

void WireInvariants::stand_in_for_late_messages(std::int64_t now_ns,
                                                std::vector<hal::CanFrame>& sent) {
  if (tx_timing_.empty()) {
    for (const auto& [id, cycle] :
         {tx<can::TCU_ClutchCommand>(), tx<can::TCU_GearCommand>(), tx<can::TCU_EngineRequest>(),
          tx<can::TCU_Status>(), tx<can::TCU_Estimates1>(), tx<can::TCU_Estimates2>(),
          tx<can::TCU_Faults>()}) {
      TxTiming t;
      t.frame_id = id;
      t.cycle_ns = cycle;
      tx_timing_.push_back(t);
    }
  }
  for (TxTiming& t : tx_timing_) {
    bool came = false;
    for (const hal::CanFrame& frame : sent) {
      if (frame.id != t.frame_id || frame.is_extended()) continue;
      if (t.seen && now_ns - t.last_real_ns > t.cycle_ns + kStepToleranceNs) {
        ++t.late;
        t.worst_late_ns = std::max(t.worst_late_ns, now_ns - t.last_real_ns - t.cycle_ns);
      }
      t.seen = true;
      t.last_real_ns = now_ns;
      t.last_ns = now_ns;
      t.last = frame;
      came = true;
    }
    if (came || !t.seen || now_ns - t.last_ns < t.cycle_ns) continue;
    hal::CanFrame stand_in = t.last;
    if (t.frame_id == can::TCU_GearCommand::kFrameId) {
      can::TCU_GearCommand::Raw raw{};
      if (can::TCU_GearCommand::unpack(stand_in.payload(), raw).frame_done()) {
        raw.GearActuatorRequest = 0;  // Hold
        static_cast<void>(can::TCU_GearCommand::pack(raw, stand_in.payload()));
      }
    }
    sent.push_back(stand_in);
    t.last_ns = now_ns;
  }
}

std::string WireInvariants::format_wire_view() const {
  std::string view;
  if (transient_losses_ > 0) {
    view = "  wire view           : " + std::to_string(transient_losses_) +
           " message losses ended before the TCU's next TCU_Status: its reaction to them does "
           "not show on the wire (not judged)\n";
  }
  if (judge_tx_timing_) return view;
  std::string text;
  for (const TxTiming& t : tx_timing_) {
    if (t.late == 0) continue;
    std::array<char, 160> line{};
    std::snprintf(line.data(), line.size(), "%s0x%03X %llu times (worst %.1f ms late)",
                  text.empty() ? "" : ", ", static_cast<unsigned>(t.frame_id),
                  static_cast<unsigned long long>(t.late),
                  static_cast<double>(t.worst_late_ns) * 1e-6);
    text += line.data();
  }
  return view + "  TCU message timing  : " +
         (text.empty() ? std::string("every message within its cycle time + 1 ms")
                       : "later than cycle time + 1 ms (not judged in real time): " + text) +
         "\n";
}

void WireInvariants::finish() {
  flush(last_mode_);
}

void WireInvariants::flush(int mode) {
  // Did a loss end within this batch (a delivery after more than three cycles)?
  if (rx_last_.empty()) {
    for (const auto& [id, cycle] :
         {tx<can::ECU_EngineData>(), tx<can::ECU_EngineStatus>(), tx<can::CLU_ClutchStatus>(),
          tx<can::GEA_GearStatus>(), tx<can::SPD_PrimarySpeed>(), tx<can::SPD_OutputSpeed>(),
          tx<can::SPD_FlywheelSpeed>(), tx<can::DRV_DriverControls>()}) {
      rx_last_.emplace_back(id, -1);
      rx_cycle_ns_.push_back(cycle);
    }
  }
  bool transient = false;
  for (const Pending& p : pending_) {
    if (!rx_started_) {
      rx_started_ = true;
      rx_start_ns_ = p.now_ns;
    }
    for (const hal::CanFrame& frame : p.delivered) {
      for (std::size_t k = 0; k < rx_last_.size(); ++k) {
        if (frame.id != rx_last_[k].first || frame.is_extended()) continue;
        const std::int64_t since =
            p.now_ns - (rx_last_[k].second >= 0 ? rx_last_[k].second : rx_start_ns_);
        if (since > 3 * rx_cycle_ns_[k] + kStepToleranceNs) transient = true;
        rx_last_[k].second = p.now_ns;
      }
    }
  }
  if (transient) {
    ++transient_losses_;
    mode = 0;  // Init: nothing demanded
  }
  diagnostics_.mode = static_cast<firmware::OperatingMode>(mode);
  diagnostics_.sequencer.lockup_commanded = false;
  while (!pending_.empty()) {
    Pending& p = pending_.front();
    for (const hal::CanFrame& frame : p.delivered)
      invariants_.delivered(frame, p.now_ns);
    diagnostics_.signals.clutch_capacity_nm = p.reported_clutch_nm;
    invariants_.check(p.now_ns, p.sent, diagnostics_, p.plant);
    spare_.push_back(std::move(p));
    pending_.pop_front();
  }
}

}  // namespace flyshift::plant::hil
