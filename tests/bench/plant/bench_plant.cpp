// Plant speed: steps per second, and the real-time factor of the paper's up-shift
// manoeuvre at the default 0.1 ms step (target: >= 1000x real time on one core).
#include <benchmark/benchmark.h>

#include "flyshift/model/plant.hpp"
#include "flyshift/model/scripted_driver.hpp"
#include "flyshift/model/units.hpp"

namespace flyshift::model {
namespace {

void BM_PlantStepLocked(benchmark::State& state) {
  Plant plant(fat_configuration());
  plant.reset({40.0, 2, 0.7, 400.0});
  PlantInputs in;
  in.tvo = 0.7;
  in.clutch_capacity_command_nm = 400.0;
  in.gear_command = 2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.step(in).truth.speeds.w_l_rad_s);
    if (plant.output().truth.speeds.w_e_rad_s > rpm_to_rad_s(5500.0))
      plant.reset({40.0, 2, 0.7, 400.0});
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantStepLocked);

void BM_PlantStepSlipping(benchmark::State& state) {
  Plant plant(fat_configuration());
  plant.reset({40.0, 2, 0.7, 400.0});
  PlantInputs in;
  in.tvo = 0.7;
  in.clutch_capacity_command_nm = 60.0;  // too little to hold: the clutch slips
  in.gear_command = 2;
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.step(in).truth.speeds.w_l_rad_s);
    if (plant.output().truth.speeds.w_e_rad_s > rpm_to_rad_s(5500.0))
      plant.reset({40.0, 2, 0.7, 400.0});
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantStepSlipping);

// The whole up-shift test I -> IV from 10 km/h to 125 km/h, FAT or MT, scripted driver.
void BM_UpshiftManoeuvre(benchmark::State& state) {
  const bool fat = state.range(0) == 1;
  const PlantConfiguration configuration = fat ? fat_configuration() : mt_configuration();
  ScriptedDriverParameters parameters;
  parameters.max_gear = 4;
  parameters.lift_pedal_during_shift = !fat;
  double simulated_s = 0.0;
  long long steps = 0;
  for (auto _ : state) {
    Plant plant(configuration);
    ScriptedDriver driver(parameters);
    driver.reset(1);
    plant.reset({10.0, 1, parameters.tvo, parameters.clutch_closed_capacity_nm});
    long long k = 0;
    while (plant.output().truth.v_m_s < kmh_to_m_s(125.0) && k < 600000) {
      const DriverCommand command =
          driver.step(static_cast<double>(k) * configuration.step_s,
                      rad_s_to_rpm(plant.output().sensors.engine_speed_rad_s));
      PlantInputs in;
      in.tvo = command.tvo;
      in.clutch_capacity_command_nm = command.clutch_capacity_command_nm;
      in.gear_command = command.gear_command;
      plant.step(in);
      ++k;
    }
    simulated_s += plant.output().truth.t_s;
    steps += k;
  }
  state.SetItemsProcessed(steps);
  // Simulated seconds per wall-clock second: the real-time factor.
  state.counters["real_time_factor"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.SetLabel(fat ? "fat" : "mt");
}
BENCHMARK(BM_UpshiftManoeuvre)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace flyshift::model

BENCHMARK_MAIN();
