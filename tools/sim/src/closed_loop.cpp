#include "flyshift/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "flyshift/firmware/calibration_table.hpp"
#include "flyshift/hal/clock.hpp"
#include "flyshift/hal/memory_bus.hpp"
#include "flyshift/model/coefficients.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/plant/vehicle_can_adapter.hpp"
#include "flyshift/sim/vehicle_side.hpp"

namespace flyshift::sim {

namespace {

firmware::ShiftStrategy strategy_of(const std::string& name) {
  if (name == "min_slip") return firmware::ShiftStrategy::min_slip;
  if (name == "comfort") return firmware::ShiftStrategy::comfort;
  return firmware::ShiftStrategy::max_power;
}

}  // namespace

scenario::Result<firmware::Calibration<double>> build_calibration(
    const scenario::Scenario& scenario, const model::PlantConfiguration& configuration,
    bool baseline) {
  firmware::Calibration<double> c{};
  const model::DrivelineParameters& d = configuration.driveline;
  const model::DesignCoefficients k = model::design_coefficients(d, configuration.vehicle);
  c.has_planetary = d.has_planetary;
  c.J_1_kg_m2 = d.J_1_kg_m2;
  c.J_f_kg_m2 = d.has_planetary ? d.J_f_kg_m2 : 0.0;
  c.J_p_kg_m2 = d.J_p_kg_m2;
  c.J_l_kg_m2 = k.J_l;
  c.k_f_n_m_s2 = d.has_planetary ? d.k_f_n_m_s2 : 0.0;
  c.alpha_p = k.alpha_p;
  c.alpha_s = k.alpha_s;
  c.mass_kg = configuration.vehicle.mass_kg;
  c.wheel_radius_m = configuration.vehicle.wheel_radius_m;
  c.final_drive_ratio = configuration.vehicle.final_drive_ratio;
  c.coastdown_f0_n = configuration.vehicle.coastdown_f0_n;
  c.coastdown_f2_n_s2_m2 = configuration.vehicle.coastdown_f2_n_s2_m2;
  for (std::size_t g = 0; g < c.gear_ratios.size(); ++g)
    c.gear_ratios[g] = d.gear_ratios[g];
  c.clutch_hold_capacity_nm = configuration.clutch.max_capacity_nm;
  c.engine_request_max_nm = configuration.engine.max_torque_nm;

  const scenario::TcuSettings settings = scenario.tcu.value_or(scenario::TcuSettings{});
  c.strategy = baseline ? firmware::ShiftStrategy::amt_baseline : strategy_of(settings.strategy);
  c.schedule_mode = settings.schedule == "speed_maps" ? firmware::ScheduleMode::speed_maps
                                                      : firmware::ScheduleMode::rpm_rule;
  c.max_auto_gear = settings.max_gear;
  if (scenario.driver) {
    c.upshift_rpm = scenario.driver->upshift_rpm;
    c.downshift_rpm = scenario.driver->downshift_rpm;
    c.max_auto_gear = std::min(c.max_auto_gear, scenario.driver->max_gear);
  }
  for (const scenario::ParameterOverride& override : settings.calibration) {
    bool found = false;
    for (const auto& parameter : firmware::kCalibrationParameters<double>) {
      if (parameter.name == override.name) {
        c.*parameter.member = override.value;
        found = true;
      }
    }
    if (!found) {
      return scenario::InputError{scenario.source_file, override.line, 0,
                                  "tcu.calibration." + override.name,
                                  "unknown calibration parameter"};
    }
  }
  const firmware::CalibrationCheck check = firmware::validate(c);
  if (!check.ok()) {
    std::size_t line = 0;
    for (const scenario::ParameterOverride& override : settings.calibration) {
      if (override.name == check.parameter) line = override.line;
    }
    return scenario::InputError{scenario.source_file, line, 0,
                                "tcu.calibration." + std::string(check.parameter),
                                "invalid calibration: " + std::string(check.reason)};
  }
  return c;
}

ClosedLoopResult run_closed_loop(const scenario::Scenario& scenario,
                                 const model::PlantConfiguration& configuration,
                                 const firmware::Calibration<double>& calibration,
                                 const ClosedLoopHooks& hooks) {
  ClosedLoopResult result;
  VehicleSide vehicle(scenario, configuration, calibration.step_s);

  hal::SimulatedClock clock;
  hal::MemoryBus bus(&clock, false);
  auto tcu_node = std::make_unique<hal::StaticMemoryBusNode<512>>(bus);
  auto vehicle_node = std::make_unique<hal::StaticMemoryBusNode<512>>(bus);
  auto other_node = std::make_unique<hal::StaticMemoryBusNode<1>>(bus);  // sends only
  auto tcu = std::make_unique<firmware::Tcu<double>>();
  static_cast<void>(tcu->configure(calibration));

  SafetyInvariants invariants({calibration.clutch_open_threshold_nm,
                               calibration.clutch_open_threshold_nm + 0.5,
                               calibration.lockup_slip_rpm, 2.0, calibration.engine_request_min_nm,
                               calibration.engine_request_max_nm});
  std::vector<hal::CanFrame> to_tcu;
  std::vector<hal::CanFrame> from_vehicle;
  std::vector<hal::CanFrame> from_others;
  std::vector<hal::CanFrame> controller_errors;
  std::vector<hal::CanFrame> from_tcu(firmware::kMaxTxFramesPerStep);
  to_tcu.reserve(64);
  from_vehicle.reserve(64);
  const double grade_settle_s = 2.0;
  hal::CanFrame frame_scratch{};

  for (long long k = 0; k < vehicle.step_count(); ++k) {
    const std::int64_t now_ns = static_cast<std::int64_t>(k) * vehicle.step_ns();
    static_cast<void>(clock.advance_to_ns(now_ns));
    const double t_s = static_cast<double>(now_ns) * 1e-9;
    if (hooks.before_step) hooks.before_step(now_ns, vehicle.adapter());

    from_vehicle.clear();
    vehicle.transmit(now_ns, from_vehicle);
    for (const hal::CanFrame& frame : from_vehicle)
      static_cast<void>(vehicle_node->send(frame));
    if (hooks.other_nodes) {
      from_others.clear();
      hooks.other_nodes(now_ns, from_others);
      for (const hal::CanFrame& frame : from_others)
        static_cast<void>(other_node->send(frame));
    }
    if (hooks.tcu_controller) {
      controller_errors.clear();
      hooks.tcu_controller(now_ns, controller_errors);
      for (const hal::CanFrame& frame : controller_errors)
        tcu_node->report_controller_error(frame);
    }
    if (hooks.reset_tcu && hooks.reset_tcu(now_ns)) {
      static_cast<void>(tcu->configure(calibration));
      invariants.restarted(now_ns);
    }
    // The other node keeps nothing: it only sends.
    while (other_node->receive(frame_scratch) == hal::ReceiveStatus::kReceived) {
    }
    to_tcu.clear();
    hal::CanFrame frame{};
    while (tcu_node->receive(frame) == hal::ReceiveStatus::kReceived) {
      to_tcu.push_back(frame);
      invariants.delivered(frame, now_ns);
    }
    from_tcu.resize(firmware::kMaxTxFramesPerStep);
    if (hooks.around_tcu_step) hooks.around_tcu_step(true);
    const std::size_t sent = tcu->step(now_ns, to_tcu, from_tcu);
    if (hooks.around_tcu_step) hooks.around_tcu_step(false);
    from_tcu.resize(sent);
    for (const hal::CanFrame& out : from_tcu)
      static_cast<void>(tcu_node->send(out));
    while (vehicle_node->receive(frame) == hal::ReceiveStatus::kReceived) {
      vehicle.receive(now_ns, frame);
    }
    result.frames_to_tcu += to_tcu.size();
    result.frames_from_tcu += sent;
    ++result.tcu_steps;

    // Observer accuracy against the truth at the step's instant (before the plant moves on).
    const model::PlantTruth truth = vehicle.output().truth;
    const bool go_on = vehicle.advance(now_ns);
    const model::PlantOutput& output = vehicle.output();
    const firmware::TcuDiagnostics<double>& diag = tcu->diagnostics();
    invariants.check(now_ns, from_tcu, diag, output);
    ObserverAccuracy& accuracy = result.observer;
    if (configuration.driveline.has_planetary && diag.estimates.valid) {
      const double scale = std::max(std::abs(truth.w_f_rad_s), 50.0);
      accuracy.max_flywheel_speed_error_pct =
          std::max(accuracy.max_flywheel_speed_error_pct,
                   100.0 * std::abs(diag.estimates.w_f_rad_s - truth.w_f_rad_s) / scale);
    }
    // Grade: judged from 2 s after the start and after every slope change (the issue's
    // settling window), while locked in a gear and not shifting.
    double last_change_s = 0.0;
    for (const auto& change : scenario.slope_profile) {
      if (change.t_s <= t_s) last_change_s = change.t_s;
    }
    if (t_s > last_change_s + grade_settle_s && t_s > grade_settle_s &&
        truth.mechanical_gear != 0 && diag.estimates.valid &&
        truth.clutch_state == model::ClutchState::locked && !diag.sequencer.shift_in_progress) {
      ++accuracy.grade_samples;
      const double grade_pct = 100.0 * vehicle.slope_at(t_s);
      accuracy.max_grade_error_pct_points = std::max(
          accuracy.max_grade_error_pct_points, std::abs(diag.estimates.grade_pct - grade_pct));
    }
    if (truth.clutch_state == model::ClutchState::slipping && truth.clutch_capacity_nm > 20.0 &&
        diag.estimates.topology == firmware::ObserverTopology::slipping) {
      ++accuracy.slipping_samples;
      const double error_nm = std::abs(diag.estimates.T_cl_nm - truth.T_cl_nm);
      accuracy.max_slipping_clutch_error_pct = std::max(
          accuracy.max_slipping_clutch_error_pct, 100.0 * error_nm / truth.clutch_capacity_nm);
      accuracy.max_slipping_clutch_error_rated_pct =
          std::max(accuracy.max_slipping_clutch_error_rated_pct,
                   100.0 * error_nm / configuration.clutch.max_capacity_nm);
      accuracy.slipping_errors_pct.push_back(100.0 * error_nm / truth.clutch_capacity_nm);
    }
    if (hooks.sink) hooks.sink(StepView{now_ns, output, vehicle.inputs(), diag, to_tcu, from_tcu});
    if (!go_on) break;
  }
  if (!result.observer.slipping_errors_pct.empty()) {
    std::vector<double>& errors = result.observer.slipping_errors_pct;
    std::sort(errors.begin(), errors.end());
    result.observer.p95_slipping_clutch_error_pct = errors[errors.size() * 95 / 100];
    errors.clear();
    errors.shrink_to_fit();
  }
  result.summary = vehicle.summary();
  result.safety = invariants.report();
  result.final_diagnostics = tcu->diagnostics();
  return result;
}

}  // namespace flyshift::sim
