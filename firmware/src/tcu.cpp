#include "flyshift/firmware/tcu.hpp"

#include <cmath>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/hal/clock.hpp"

namespace flyshift::firmware {

namespace {

namespace can = flyshift::can;

// The firmware's enums are sent as the contract's values (TCU_Status): each cast below is
// checked here, so the DBC and the code cannot drift apart.
template <typename Ours, typename Contract>
constexpr bool same_value(Ours ours, Contract contract) {
  return static_cast<unsigned>(ours) == static_cast<unsigned>(contract);
}
using PhaseValue = can::TCU_Status::ShiftPhaseValue;
static_assert(same_value(ShiftPhase::drive, PhaseValue::Drive));
static_assert(same_value(ShiftPhase::clutch_release, PhaseValue::ClutchRelease));
static_assert(same_value(ShiftPhase::neutral, PhaseValue::Neutral));
static_assert(same_value(ShiftPhase::gear_engage, PhaseValue::GearEngage));
static_assert(same_value(ShiftPhase::ratio_change, PhaseValue::RatioChange));
static_assert(same_value(ShiftPhase::clutch_engage, PhaseValue::ClutchEngage));
static_assert(same_value(ShiftPhase::torque_restore, PhaseValue::TorqueRestore));
static_assert(same_value(ShiftPhase::abort, PhaseValue::Abort));
static_assert(same_value(ShiftPhase::safe_state, PhaseValue::SafeState));
using StrategyValue = can::TCU_Status::ShiftStrategyValue;
static_assert(same_value(ShiftStrategy::max_power, StrategyValue::MaxPower));
static_assert(same_value(ShiftStrategy::min_slip, StrategyValue::MinSlip));
static_assert(same_value(ShiftStrategy::comfort, StrategyValue::Comfort));
static_assert(same_value(ShiftStrategy::amt_baseline, StrategyValue::AmtBaseline));
using DirectionValue = can::TCU_Status::ShiftDirectionValue;
static_assert(same_value(ShiftDirection::none, DirectionValue::None));
static_assert(same_value(ShiftDirection::up, DirectionValue::Upshift));
static_assert(same_value(ShiftDirection::down, DirectionValue::Downshift));

using ClutchModeValue = can::TCU_ClutchCommand::ClutchControlModeValue;
static_assert(same_value(ClutchControl::open, ClutchModeValue::Open));
static_assert(same_value(ClutchControl::position, ClutchModeValue::Position));
static_assert(same_value(ClutchControl::hold, ClutchModeValue::Hold));
using GearRequestValue = can::TCU_GearCommand::GearActuatorRequestValue;
static_assert(same_value(GearRequest::hold, GearRequestValue::Hold));
static_assert(same_value(GearRequest::disengage, GearRequestValue::Disengage));
static_assert(same_value(GearRequest::engage, GearRequestValue::Engage));
using InterventionValue = can::TCU_EngineRequest::TorqueInterventionModeValue;
static_assert(same_value(InterventionMode::none, InterventionValue::None));
static_assert(same_value(InterventionMode::limit, InterventionValue::Limit));
static_assert(same_value(InterventionMode::set, InterventionValue::Set));
using OperatingModeValue = can::TCU_Status::TcuOperatingModeValue;
static_assert(same_value(OperatingMode::init, OperatingModeValue::Init));
static_assert(same_value(OperatingMode::normal, OperatingModeValue::Normal));
static_assert(same_value(OperatingMode::degraded, OperatingModeValue::Degraded));
static_assert(same_value(OperatingMode::limp_home, OperatingModeValue::LimpHome));
static_assert(same_value(OperatingMode::safe_state, OperatingModeValue::SafeState));

}  // namespace

template <typename Scalar>
CalibrationCheck Tcu<Scalar>::configure(const Calibration<Scalar>& calibration) {
  const CalibrationCheck check = validate(calibration);
  calibration_valid_ = check.ok();
  calibration_ = calibration_valid_ ? calibration : Calibration<Scalar>{};
  period_ns_ = static_cast<std::int64_t>(std::llround(to_double(calibration_.step_s) * 1e9));
  // Init ends once every message the car has was received: a car without the planetary has no
  // flywheel speed sensor, and used to wait in Init for ever.
  std::uint32_t required_rx = kAllRxMessages;
  if (!calibration_.has_planetary) required_rx &= ~bit_of(RxMessage::flywheel_speed);
  // A restart in full: each stage and unit by one assignment or its configure (members reset
  // one by one were forgotten).
  clock_ = StepClock{};
  receive_ = ReceiveStage<Scalar>{required_rx};
  conditioning_ = SignalConditioning<Scalar>{};
  monitor_ = MonitorAssembly<Scalar>{};
  arbitration_ = ModeArbitration{};
  guard_ = OutputGuard<Scalar>{};
  transmit_ = TransmitStage<Scalar>{};
  observer_.configure(calibration_);
  speed_plausibility_.configure(calibration_);
  clutch_tracking_.configure(calibration_);
  shift_.configure(calibration_);
  diag_ = TcuDiagnostics<Scalar>{};
  diag_.calibration = check;
  if (!calibration_valid_) shift_.sequencer().enter_safe_state();
  return check;
}

template <typename Scalar>
void Tcu<Scalar>::start(std::int64_t now_ns) {
  clock_.start(now_ns);
  receive_.start(now_ns);
  transmit_.start(now_ns);
}

template <typename Scalar>
std::size_t Tcu<Scalar>::step(std::int64_t now_ns, std::span<const hal::CanFrame> received,
                              std::span<hal::CanFrame> to_send) {
  if (!clock_.started()) start(now_ns);
  const std::int64_t now = clock_.tick(now_ns, period_ns_);
  const Reception& reception = receive_.run(now, received);
  condition(now, reception);
  control(now, reception);
  const TransmitReport<Scalar> report{receive_.signals(), shift_.sequencer().outputs(),
                                      observer_.estimates(), arbitration_.arbitration().verdict};
  return transmit_.run(now, guard_, report, calibration_, to_send);
}

// Condition, and the units that judge the conditioned signals.
template <typename Scalar>
void Tcu<Scalar>::condition(std::int64_t now, const Reception& reception) {
  const VehicleSignals<Scalar>& s = receive_.signals();
  const ConditionedSignals<Scalar>& conditioned =
      conditioning_.run(now, s, reception, transmit_.sent_clutch_command(), calibration_);
  if (conditioned.clutch_report_fresh) {
    clutch_tracking_.report(now, s.clutch_capacity_nm, conditioned.clutch_model_nm,
                            transmit_.sent_clutch_command().commanded);
  }
  observer_.update(conditioned.observer, conditioned.topology);
  static_cast<void>(speed_plausibility_.update(
      speed_plausibility_inputs(s, reception, conditioned, observer_.estimates().w_f_rad_s)));
}

// Monitor inputs, mode arbitration, the shift machine and the output guard.
template <typename Scalar>
void Tcu<Scalar>::control(std::int64_t now, const Reception& reception) {
  const VehicleSignals<Scalar>& s = receive_.signals();
  const SequencerOutputs<Scalar>& q = shift_.sequencer().outputs();
  MonitorEvidence evidence{};
  evidence.calibration_valid = calibration_valid_;
  evidence.sequencer_safe_state = shift_.sequencer().in_safe_state();
  evidence.last_abort = q.last_abort;
  evidence.clutch_tracking_fault = clutch_tracking_.faulty();
  evidence.observer_diverged = observer_.estimates().diverged;
  evidence.step_timing_fault = clock_.timing_fault();
  evidence.engine_e2e_error_recent =
      !reception.ok(RxMessage::engine_data) &&
      receive_.supervisor(RxMessage::engine_data).recent_e2e_error(now);
  const MonitorInputs monitor =
      monitor_.run(s, reception, speed_plausibility_.verdict(), evidence, calibration_);
  const Arbitration& arbitration = arbitration_.run(monitor, s.selector, s.gear_fault);
  const ShiftStep<Scalar>& shift =
      shift_.run(now, arbitration, monitor, s, conditioning_.conditioned(), monitor_.v_kmh(),
                 observer_.estimates().grade_pct, observer_, calibration_);
  guard_.run(arbitration.verdict.mode, shift, q);
}

template <typename Scalar>
const TcuDiagnostics<Scalar>& Tcu<Scalar>::diagnostics() const {
  // Before the first step (after configure) the diagnostics are the defaults configure set.
  if (clock_.steps() == 0) return diag_;
  const Arbitration& arbitration = arbitration_.arbitration();
  diag_.mode = arbitration.verdict.mode;
  diag_.faults = arbitration.verdict.faults;
  diag_.signals = receive_.signals();
  diag_.estimates = observer_.estimates();
  diag_.sequencer = shift_.sequencer().outputs();
  diag_.scheduler_target = shift_.last_step().target_gear;
  diag_.clutch_position_target_pct = clutch_position_pct(guard_.clutch().capacity_nm, calibration_);
  for (std::size_t k = 0; k < kRxMessageCount; ++k) {
    const RxSupervisor& supervisor = receive_.supervisor(static_cast<RxMessage>(k));
    diag_.rx[k] = supervisor.counters();
    diag_.rx_ok[k] = supervisor.ok();
  }
  diag_.foreign_frames = receive_.foreign_frames();
  diag_.bus_state = receive_.bus_state().state();
  diag_.bus_off_events = static_cast<std::uint32_t>(receive_.bus_state().bus_off_events());
  diag_.speed_plausibility = speed_plausibility_.verdict();
  diag_.clutch_tracking_fault = clutch_tracking_.faulty();
  diag_.gear_actuator_timeout = monitor_.gear_actuator_timeout();
  diag_.selector_plausible = monitor_.selector_plausible();
  diag_.timing_faults = clock_.timing_faults();
  diag_.tx_overflows = transmit_.overflows();
  diag_.tx_refused = transmit_.refused();
  diag_.steps = clock_.steps();
  return diag_;
}

template class Tcu<double>;
template class Tcu<float>;
template class Tcu<Q40_24>;

}  // namespace flyshift::firmware
