// libFuzzer target: the firmware's `step` (flyshift::firmware::Tcu<double>) fed arbitrary
// frame sequences, with the plant-free safety invariants (tools/sim OutputInvariants)
// asserted after every step: engine requests within limits and only in the handshake and
// the modes that allow them, gear commands only with the clutch commanded and reported
// open, every received message's loss answered by its documented mode, the TX schedule
// (every message within its cycle plus one step), the TX whitelist with valid E2E, SafeState
// latched and Init never re-entered. The invariants that need the plant's truth (the gear
// moving under a closed clutch, lock-up with slip) cannot be judged here; SIL checks them.
//
// The input is a little program for the rest of the car. A built-in vehicle sends every
// message the TCU receives on its DBC cycle, packed and E2E-protected, from a payload that
// starts as a car cruising in second gear; the records change what it sends and when:
//   0  run 1..256 steps                  4  the next step's spacing: 0..12.75 ms, 1 s, or
//   1  XOR 8 bytes into a payload           backwards
//   2  a fault on a message for 1..256   5  advance the vehicle's clock only (late
//      frames: silent, frozen counter,      timestamps) by 0..255 ms
//      bad CRC, wrong length, from the   6  a burst of 1..64 copies of the last raw frame
//      future, replayed, duplicated,     7  the TCU reconfigured (the driver's reset)
//      RTR, extended id, FD
//   3  one raw frame: any id, kind, length, data and timestamp offset
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/sim/output_invariants.hpp"
#include "fuzz_check.hpp"

namespace {

namespace can = flyshift::can;
namespace fw = flyshift::firmware;
using flyshift::hal::CanFlag;
using flyshift::hal::CanFrame;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint32_t kMaxSteps = 6000;  // per input, so that one input stays fast

// Reads the input front to back; zeros once it is used up.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0U; }

  // The steps of the leading run records (record 0), as run() would count them, capped at
  // kMaxSteps; consumes them. The state after them depends on that count alone.
  std::uint32_t leading_run_steps() {
    std::uint32_t steps = 0;
    while (!empty() && steps < kMaxSteps && (data_[at_] & 7U) == 0) {
      ++at_;
      steps = std::min(steps + 1U + byte(), kMaxSteps);
    }
    return steps;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

enum class Fault : std::uint8_t {
  none,
  silent,
  frozen_counter,
  bad_crc,
  wrong_length,
  from_the_future,
  replayed,
  duplicated,
  remote,
  extended,
  fd,
  count,
};

struct Channel {
  std::uint32_t id = 0;
  std::int64_t cycle_ns = 0;
  std::size_t length = 0;
  std::uint8_t (*crc)(std::span<const std::uint8_t>) = nullptr;
  std::array<std::uint8_t, 8> payload{};
  std::uint8_t counter = 0;
  std::int64_t next_ns = 0;
  Fault fault = Fault::none;
  int fault_frames = 0;
  CanFrame last{};
  bool have_last = false;
};

template <typename M>
Channel channel(const typename M::template Physical<double>& physical) {
  Channel c;
  c.id = M::kFrameId;
  c.cycle_ns = static_cast<std::int64_t>(M::kCycleTime_ms) * kMs;
  c.length = M::kLengthBytes;
  c.crc = [](std::span<const std::uint8_t> payload) { return M::e2e_crc(payload); };
  static_cast<void>(M::pack(physical, std::span<std::uint8_t>(c.payload.data(), M::kLengthBytes)));
  return c;
}

// The car cruising in second gear at 2000 rpm, clutch locked, selector D (RxMessage order).
std::array<Channel, fw::kRxMessageCount> cruising_car() {
  constexpr double kEngineRpm = 2000.0;
  constexpr double kOutputRpm = kEngineRpm / 2.2;
  can::ECU_EngineData::Physical<double> engine{};
  engine.EngineRunning = true;
  engine.EngineSpeedValid = true;
  engine.EngineTorqueValid = true;
  engine.EngineSpeed_rpm = kEngineRpm;
  engine.EngineTorqueActual_Nm = 60.0;
  engine.EngineTorqueDriverDemand_Nm = 60.0;
  can::ECU_EngineStatus::Physical<double> status{};
  status.EngineFaultState = can::ECU_EngineStatus::EngineFaultStateValue::NoFault;
  status.AcceleratorPedal_pct = 30.0;
  status.EngineTorqueMaxAvailable_Nm = 180.0;
  can::CLU_ClutchStatus::Physical<double> clutch{};
  clutch.ClutchActuatorState = can::CLU_ClutchStatus::ClutchActuatorStateValue::Holding;
  clutch.ClutchCapacityMeasured_Nm = 400.0;
  clutch.ClutchFaultCode = can::CLU_ClutchStatus::ClutchFaultCodeValue::None;
  can::GEA_GearStatus::Physical<double> gear{};
  gear.GearActuatorState = can::GEA_GearStatus::GearActuatorStateValue::Holding;
  gear.GearEngaged = can::GEA_GearStatus::GearEngagedValue::Gear2;
  gear.SelectorForkPosition_mm = 8.0;
  gear.GearFaultCode = can::GEA_GearStatus::GearFaultCodeValue::None;
  can::SPD_PrimarySpeed::Physical<double> primary{};
  primary.PrimarySpeedQuality = can::SPD_PrimarySpeed::PrimarySpeedQualityValue::Valid;
  primary.PrimaryShaftSpeed_rpm = kEngineRpm;
  can::SPD_OutputSpeed::Physical<double> output{};
  output.OutputSpeedQuality = can::SPD_OutputSpeed::OutputSpeedQualityValue::Valid;
  output.OutputShaftSpeed_rpm = kOutputRpm;
  can::SPD_FlywheelSpeed::Physical<double> flywheel{};
  flywheel.FlywheelSpeedQuality = can::SPD_FlywheelSpeed::FlywheelSpeedQualityValue::Valid;
  flywheel.FlywheelSpeed_rpm = 4.0 / 3.5 * kEngineRpm - 2.0 * kOutputRpm;  // eq. 6
  can::DRV_DriverControls::Physical<double> driver{};
  driver.SelectorPosition = can::DRV_DriverControls::SelectorPositionValue::Drive;
  return {channel<can::ECU_EngineData>(engine),      channel<can::ECU_EngineStatus>(status),
          channel<can::CLU_ClutchStatus>(clutch),    channel<can::GEA_GearStatus>(gear),
          channel<can::SPD_PrimarySpeed>(primary),   channel<can::SPD_OutputSpeed>(output),
          channel<can::SPD_FlywheelSpeed>(flywheel), channel<can::DRV_DriverControls>(driver)};
}

// The steps run, with libFuzzer's final stats (-print_final_stats=1): what an input costs
// is its steps; those a kept cruising state saved are not counted.
struct StepStats {
  std::uint64_t inputs = 0;
  std::uint64_t steps = 0;
  StepStats() = default;
  StepStats(const StepStats&) = delete;
  StepStats& operator=(const StepStats&) = delete;
  StepStats(StepStats&&) = delete;
  StepStats& operator=(StepStats&&) = delete;
  ~StepStats() {
    if (inputs == 0) return;
    std::fprintf(stderr, "stat::tcu_steps: %llu\nstat::tcu_steps_per_input: %llu\n",
                 static_cast<unsigned long long>(steps),
                 static_cast<unsigned long long>(steps / inputs));
  }
};

StepStats& step_stats() {
  static StepStats stats;
  return stats;
}

// Copyable, so that a configured or cruising state can be kept and copied per input instead
// of being built again: a copy is exact (the TCU's state is plain data), so an input starts
// from the very state its own prefix would have led to.
class Harness {
 public:
  Harness() : invariants_(limits()) {
    static_cast<void>(tcu_.configure(fw::Calibration<double>{}));
    FLYSHIFT_FUZZ_CHECK(tcu_.diagnostics().calibration.ok());
  }

  [[nodiscard]] std::uint32_t steps() const { return steps_; }

  // `count` steps of the cruising car, as run records do.
  void cruise(std::uint32_t count) {
    while (steps_ < count)
      step();
  }

  void run(Input& in) {
    while (!in.empty() && steps_ < kMaxSteps) {
      const std::uint8_t tag = in.byte();
      const auto which = static_cast<std::size_t>((tag >> 3U) % fw::kRxMessageCount);
      switch (tag & 7U) {
        case 0:
          for (int n = 1 + in.byte(); n > 0 && steps_ < kMaxSteps; --n)
            step();
          break;
        case 1:
          for (std::uint8_t& byte : channels_[which].payload)
            byte = static_cast<std::uint8_t>(byte ^ in.byte());
          break;
        case 2:
          channels_[which].fault = static_cast<Fault>(in.byte() % static_cast<int>(Fault::count));
          channels_[which].fault_frames = 1 + in.byte();
          break;
        case 3:
          raw_frame(in);
          break;
        case 4:
          next_spacing(in.byte());
          break;
        case 5:
          vehicle_lag_ns_ += static_cast<std::int64_t>(in.byte()) * kMs;
          break;
        case 6:
          for (int n = 1 + static_cast<int>(in.byte() & 63U); n > 0 && pending_.size() < 256; --n)
            if (have_raw_) pending_.push_back(last_raw_);
          break;
        default:
          // A reset: the same object reconfigured, as the Linux port does on a restart;
          // the invariants start over with it.
          static_cast<void>(tcu_.configure(fw::Calibration<double>{}));
          invariants_ = flyshift::sim::OutputInvariants(limits());
          accepted_before_ = {};
          break;
      }
    }
  }

  // One line on where the input took the TCU (FLYSHIFT_FUZZ_TRACE=1, to check the seeds).
  void trace() const {
    const fw::TcuDiagnostics<double>& d = tcu_.diagnostics();
    std::fprintf(stderr, "%u steps to %.3f s: TCU in %s, %u foreign frames, %u timing faults\n",
                 steps_, static_cast<double>(tcu_now_ns_) * 1e-9, fw::operating_mode_name(d.mode),
                 d.foreign_frames, d.timing_faults);
  }

 private:
  static flyshift::sim::InvariantLimits limits() {
    const fw::Calibration<double> calibration{};
    flyshift::sim::InvariantLimits l;
    l.clutch_open_threshold_nm = calibration.clutch_open_threshold_nm;
    l.engine_request_min_nm = calibration.engine_request_min_nm;
    l.engine_request_max_nm = calibration.engine_request_max_nm;
    return l;
  }

  void next_spacing(std::uint8_t b) {
    if (b == 255U) {
      spacing_ns_ = 1000 * kMs;  // a stalled host
    } else if (b == 254U) {
      spacing_ns_ = -5 * kMs;  // a clock that jumps back
    } else {
      spacing_ns_ = static_cast<std::int64_t>(b) * 50'000;  // 0 .. 12.65 ms
    }
  }

  void raw_frame(Input& in) {
    CanFrame frame{};
    const std::uint8_t kind = in.byte();
    const auto id = static_cast<std::uint32_t>(in.byte()) << 8U | in.byte();
    if ((kind & 1U) != 0) {
      frame.id = (id << 13U | static_cast<std::uint32_t>(in.byte())) & 0x1FFFFFFFU;
      frame.set(CanFlag::kExtended);
    } else {
      frame.id = id & 0x7FFU;
    }
    if ((kind & 2U) != 0) frame.set(CanFlag::kRtr);
    if ((kind & 4U) != 0) frame.set(CanFlag::kFd);
    if ((kind & 8U) != 0) frame.set(CanFlag::kError);
    frame.length = static_cast<std::uint8_t>(in.byte() % (frame.is_fd() ? 65U : 9U));
    for (std::size_t k = 0; k < frame.length; ++k)
      frame.data[k] = in.byte();
    // The contract's CRC, so that a raw frame with a contract id can pass the E2E check.
    if ((kind & 16U) != 0) {
      for (Channel& c : channels_) {
        if (c.id == frame.id && frame.length == c.length) {
          frame.data[0] = c.crc(frame.payload());
        }
      }
    }
    frame.timestamp_ns =
        now_ns_ + (static_cast<std::int64_t>(static_cast<std::int8_t>(in.byte())) * kMs);
    last_raw_ = frame;
    have_raw_ = true;
    if (pending_.size() < 256) pending_.push_back(frame);
  }

  void send(Channel& c, std::vector<CanFrame>& out) const {
    CanFrame frame{};
    frame.id = c.id;
    frame.length = static_cast<std::uint8_t>(c.length);
    std::copy_n(c.payload.begin(), c.length, frame.data.begin());
    frame.timestamp_ns = std::max<std::int64_t>(0, now_ns_ - vehicle_lag_ns_);
    frame.data[1] = static_cast<std::uint8_t>((frame.data[1] & 0xF0U) | c.counter);
    frame.data[0] = c.crc(frame.payload());
    const Fault fault = c.fault_frames > 0 ? c.fault : Fault::none;
    if (c.fault_frames > 0) --c.fault_frames;
    if (fault != Fault::frozen_counter)
      c.counter = static_cast<std::uint8_t>((c.counter + 1U) & 0x0FU);
    switch (fault) {
      case Fault::silent:
        return;
      case Fault::bad_crc:
        frame.data[0] = static_cast<std::uint8_t>(frame.data[0] ^ 0x5AU);
        break;
      case Fault::wrong_length:
        frame.length = static_cast<std::uint8_t>(c.length - 1U);
        break;
      case Fault::from_the_future:
        frame.timestamp_ns = now_ns_ + 3 * kMs;
        break;
      case Fault::replayed:
        if (c.have_last) frame = c.last;
        break;
      case Fault::duplicated:
        out.push_back(frame);
        break;
      case Fault::remote:
        frame.set(CanFlag::kRtr);
        break;
      case Fault::extended:
        frame.set(CanFlag::kExtended);
        break;
      case Fault::fd:
        frame.set(CanFlag::kFd);
        break;
      default:
        break;
    }
    if (fault != Fault::replayed) {
      c.last = frame;
      c.have_last = true;
    }
    out.push_back(frame);
  }

  void step() {
    ++steps_;
    ++step_stats().steps;
    now_ns_ += spacing_ns_;
    spacing_ns_ = kMs;
    received_.clear();
    for (Channel& c : channels_) {
      if (now_ns_ < c.next_ns) continue;
      c.next_ns = std::max(c.next_ns + c.cycle_ns, now_ns_);
      send(c, received_);
    }
    received_.insert(received_.end(), pending_.begin(), pending_.end());
    pending_.clear();
    std::array<CanFrame, fw::kMaxTxFramesPerStep + 2> sent{};
    const std::size_t count = tcu_.step(now_ns_, received_, sent);
    FLYSHIFT_FUZZ_CHECK(count <= fw::kMaxTxFramesPerStep);
    const fw::TcuDiagnostics<double>& d = tcu_.diagnostics();
    FLYSHIFT_FUZZ_CHECK(d.tx_overflows == 0 && d.tx_refused == 0);
    // The TCU's time never runs backwards; judge it on the same clock.
    tcu_now_ns_ = std::max(tcu_now_ns_, now_ns_);
    for (std::size_t k = 0; k < fw::kRxMessageCount; ++k) {
      if (d.rx[k].accepted != accepted_before_[k]) {
        invariants_.delivered(static_cast<fw::RxMessage>(k), tcu_now_ns_);
      }
      accepted_before_[k] = d.rx[k].accepted;
    }
    flyshift::sim::SafetyReport report;
    invariants_.check(tcu_now_ns_, std::span<const CanFrame>(sent.data(), count), d, report);
    if (report.violations > 0) {
      std::fprintf(stderr, "step %u at %lld ns, TCU in %s\n%s", steps_,
                   static_cast<long long>(tcu_now_ns_), fw::operating_mode_name(d.mode),
                   report.format().c_str());
      FLYSHIFT_FUZZ_CHECK(report.violations == 0);
    }
  }

  fw::Tcu<double> tcu_;
  flyshift::sim::OutputInvariants invariants_;
  std::array<Channel, fw::kRxMessageCount> channels_ = cruising_car();
  std::array<std::uint32_t, fw::kRxMessageCount> accepted_before_{};
  std::vector<CanFrame> received_;
  std::vector<CanFrame> pending_;
  CanFrame last_raw_{};
  bool have_raw_ = false;
  std::int64_t now_ns_ = 0;
  std::int64_t tcu_now_ns_ = 0;
  std::int64_t spacing_ns_ = 0;  // the first step at t = 0
  std::int64_t vehicle_lag_ns_ = 0;
  std::uint32_t steps_ = 0;
};

// The state after n plain cruising steps from t = 0 (a configured TCU for n = 0), by n.
// Every seed, and so most of what the fuzzer derives from them, starts with hundreds of
// such steps, the same for every input: each is run once (checked as always) from the
// nearest kept state below it. Speed only: an input from a kept state meets exactly the
// steps, frames and checks it would from t = 0.
class CruiseStates {
 public:
  std::unique_ptr<Harness> at(std::uint32_t steps) {
    if (kept_.empty()) kept_.emplace(0U, std::make_unique<Harness>());
    auto below = std::prev(kept_.upper_bound(steps));
    if (below->first == steps) return std::make_unique<Harness>(*below->second);
    auto harness = std::make_unique<Harness>(*below->second);
    harness->cruise(steps);
    // Bounded memory (a Harness is a few KiB); the configured TCU stays.
    if (kept_.size() >= kMaxKept) kept_.erase(std::next(kept_.begin()), kept_.end());
    kept_.emplace(steps, std::make_unique<Harness>(*harness));
    return harness;
  }

 private:
  static constexpr std::size_t kMaxKept = 1024;
  std::map<std::uint32_t, std::unique_ptr<Harness>> kept_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static CruiseStates cruise_states;
  Input in(data, size);
  const std::unique_ptr<Harness> harness = cruise_states.at(in.leading_run_steps());
  harness->run(in);
  ++step_stats().inputs;
  static const bool kTrace = std::getenv("FLYSHIFT_FUZZ_TRACE") != nullptr;
  if (kTrace) harness->trace();
  return 0;
}
