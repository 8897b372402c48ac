// flyshift-optimal: the optimal-control bound of the FAT's up shifts (issue 14, item 1).
//
//   flyshift-optimal front [--shift 1-2|2-3|3-4|all] [--scenario FILE.toml]
//                          [--strategies S,...] [--energy-weights a,b,...] [--w-time W]
//                          [--w-gap W] [--w-jerk W] [--gap-limit-pct P] [--no-bounds]
//                          [--pre-release]
//                          [--intervals N] [--csv DIR] [--verbose]
//
// For each shift it solves the up-shift problem for each clutch-energy weight (the weighted-
// sum front) and, unless --no-bounds, the two epsilon-constraint bounds (front.hpp): the least
// clutch energy for a gap no deeper than --gap-limit-pct, and the least gap depth at the AMT
// baseline's clutch energy. Where the shifts start:
//   - without --scenario, the paper's shift point (5000 rpm, TVO 0.7, flat: paper_shift_point);
//   - with --scenario, each up shift by one gear that the first strategy of --strategies makes
//     in that closed-loop scenario (SIL, as flyshift-sim closed-loop runs it), from the state
//     where it starts; every strategy's shifts are placed beside the front (its figures and its
//     cost at the front's weights against the optimum's).
// --csv DIR writes per shift front_<shift>.csv, strategies_<shift>.csv and each optimum's
// trajectory, for flyshift-plot front. Bad input: a message naming the option or file, exit 2;
// a front point that does not converge: exit 1.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "flyshift/model/configuration.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/optimal/front.hpp"
#include "flyshift/optimal/strategy_shifts.hpp"
#include "flyshift/optimal/upshift_problem.hpp"
#include "flyshift/scenario/scenario.hpp"

namespace {

namespace opt = flyshift::optimal;

constexpr int kUsageError = 2;

std::string fixed(double value, int decimals) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(decimals);
  out << value;
  return out.str();
}

int usage_error(const std::string& message) {
  std::cerr << "flyshift-optimal: error: " << message << '\n';
  return kUsageError;
}

struct FrontOptions {
  std::string shift = "all";
  std::vector<std::string> scenario_paths;
  std::optional<double> t_end_s;
  std::vector<std::string> strategies{"max_power", "min_slip", "comfort", "amt_baseline"};
  std::vector<double> energy_weights = opt::default_energy_weights();
  opt::UpshiftWeights weights;
  double gap_limit_pct = 15.0;
  bool no_bounds = false;
  bool pre_release = false;
  int intervals = 16;
  std::string csv_dir;
  bool verbose = false;
};

// One shift to bound: where it starts, and the strategies' shifts that match it.
struct ShiftCase {
  std::string scenario;  // "paper shift point", or the scenario's name
  std::string label;     // "1-2", or "2-3.2" for a scenario's second 2-3
  flyshift::model::PlantConfiguration configuration;  // the FAT car on the scenario's road
  opt::UpshiftStart start;
  std::vector<std::pair<std::string, opt::StrategyShift>> strategies;
};

void write_trajectory(const std::string& path, const opt::UpshiftResult& r) {
  std::ofstream out(path);
  out << "t_s,phase,w_e_rad_s,w_l_rad_s,w_f_rad_s,T_e_nm,T_cl_nm,T_out_nm,slip_rad_s\n";
  for (const auto& s : r.samples) {
    out << s.t_s << ',' << s.phase << ',' << s.w_e_rad_s << ',' << s.w_l_rad_s << ',' << s.w_f_rad_s
        << ',' << s.T_e_nm << ',' << s.T_cl_nm << ',' << s.T_out_nm << ',' << s.slip_rad_s << '\n';
  }
}

std::string label_of(int from_gear, int occurrence) {
  std::string label = std::to_string(from_gear) + "-" + std::to_string(from_gear + 1);
  if (occurrence > 0) label += "." + std::to_string(occurrence + 1);
  return label;
}

bool wanted(const std::string& shift, int from_gear) {
  return shift == "all" || shift == label_of(from_gear, 0);
}

// The shifts of the scenario's runs; an error message, or empty.
std::string scenario_cases(const FrontOptions& o, const std::string& path,
                           std::vector<ShiftCase>& cases) {
  auto loaded = flyshift::scenario::load_scenario(path);
  if (!loaded.ok()) return loaded.error().message();
  flyshift::scenario::Scenario scenario = loaded.value();
  if (o.t_end_s) scenario.t_end_s = *o.t_end_s;
  if (scenario.config != "fat") {
    return path + ": the bound is of the FAT car (config = \"fat\")";
  }
  if (!scenario.driver && scenario.driver_inputs.empty()) {
    return path + ": nothing drives the car: give [driver] or [[driver_inputs]]";
  }
  auto configuration = flyshift::scenario::build_configuration(scenario);
  if (!configuration.ok()) return configuration.error().message();
  const flyshift::model::PlantConfiguration& fat = configuration.value();
  bool first = true;
  for (const std::string& strategy : o.strategies) {
    auto run = opt::run_strategy(scenario, strategy);
    if (!run.ok()) return "--strategies: " + run.error().reason;
    std::printf("%s with %s: %zu up shifts, 10-100 km/h %s\n", scenario.name.c_str(),
                strategy.c_str(), run.value().upshifts.size(),
                run.value().time_10_to_100_s >= 0.0
                    ? (fixed(run.value().time_10_to_100_s, 2) + " s").c_str()
                    : "not reached");
    for (const opt::StrategyShift& s : run.value().upshifts) {
      if (!wanted(o.shift, s.start.from_gear)) continue;
      // A shift with no traction before it (coasting: T_out0 <= 0) has no gap to fill.
      if (s.record.output_torque_before_nm < 1.0) {
        if (first) {
          std::printf("  %d-%d at %.2f s: no traction before it (T_out %.1f N m), not bounded\n",
                      s.start.from_gear, s.start.from_gear + 1, s.record.start_s,
                      s.record.output_torque_before_nm);
        }
        continue;
      }
      const std::string label = label_of(s.start.from_gear, s.occurrence);
      auto it = std::find_if(cases.begin(), cases.end(), [&](const ShiftCase& c) {
        return c.scenario == scenario.name && c.label == label;
      });
      if (it == cases.end()) {
        if (!first) continue;  // only the first strategy's shifts are bounded
        cases.push_back({scenario.name, label, fat, s.start, {}});
        it = std::prev(cases.end());
      }
      it->strategies.emplace_back(strategy, s);
    }
    first = false;
  }
  return {};
}

// One strategy's shift in the closing table: its figures beside its front's least energy for
// the same gap.
struct ReportRow {
  std::string scenario;
  std::string shift;
  std::string strategy;
  flyshift::sim::ShiftRecord record;
  opt::NearestPoint nearest;
  std::optional<double> least_energy_j;
};

void print_report(const std::vector<ReportRow>& rows) {
  std::printf(
      "\nevery shift against its bound (least energy: the front's least clutch energy for the "
      "shift's own gap depth):\n");
  std::printf("  %-18s %-6s %-13s %10s %11s %16s %14s %15s %15s %13s\n", "scenario", "shift",
              "strategy", "duration_s", "gap_depth_%", "clutch_energy_kJ", "peak_jerk_m_s3",
              "least_energy_kJ", "energy_over_%", "cost_over_%");
  for (const ReportRow& r : rows) {
    std::string least = "none";
    std::string over = "-";
    if (r.least_energy_j) {
      least = fixed(*r.least_energy_j / 1000.0, 2);
      over = fixed(100.0 * (r.record.clutch_energy_j - *r.least_energy_j) / *r.least_energy_j, 1);
    }
    std::printf("  %-18s %-6s %-13s %10.3f %11.1f %16.2f %14.1f %15s %15s %13.1f\n",
                r.scenario.c_str(), r.shift.c_str(), r.strategy.c_str(),
                r.record.end_s - r.record.start_s, r.record.torque_gap_depth_pct,
                r.record.clutch_energy_j / 1000.0, r.record.peak_jerk_m_s3, least.c_str(),
                over.c_str(), r.nearest.cost_excess_pct);
  }
}

int run_front(const FrontOptions& o) {
  std::vector<ShiftCase> cases;
  for (const std::string& path : o.scenario_paths) {
    const std::size_t before = cases.size();
    if (const std::string error = scenario_cases(o, path, cases); !error.empty()) {
      return usage_error(error);
    }
    if (cases.size() == before) {
      std::printf("no up shift%s to bound in %s\n", o.shift == "all" ? "" : (" " + o.shift).c_str(),
                  path.c_str());
    }
  }
  if (o.scenario_paths.empty()) {
    const flyshift::model::PlantConfiguration fat = flyshift::model::fat_configuration();
    for (int from = 1; from <= 3; ++from) {
      if (wanted(o.shift, from)) {
        cases.push_back(
            {"paper shift point", label_of(from, 0), fat, opt::paper_shift_point(fat, from), {}});
      }
    }
  }

  opt::UpshiftSettings settings;
  settings.intervals_per_phase = o.intervals;
  settings.solver.verbose = o.verbose;
  settings.unload_from_hold = !o.pre_release;
  int failures = 0;
  std::vector<ReportRow> report;
  for (const ShiftCase& c : cases) {
    const opt::UpshiftStart& start = c.start;
    const flyshift::model::PlantConfiguration& fat = c.configuration;
    std::printf("\n%s, shift %s from %.0f rpm at %.1f km/h, T_e %.1f N m%s\n", c.scenario.c_str(),
                c.label.c_str(), flyshift::model::rad_s_to_rpm(start.w_e_rad_s),
                flyshift::model::m_s_to_kmh(start.w_l_rad_s * fat.vehicle.wheel_radius_m /
                                            fat.vehicle.final_drive_ratio),
                start.T_e_nm,
                start.from_gear == 3 ? "  (tau < i*: the flywheel works against the shift)" : "");
    std::printf("  front (w_t %.3g, w_gap %.3g, w_jerk %.3g):\n", o.weights.time_per_s,
                o.weights.gap, o.weights.jerk);
    std::printf(
        "    w_E/kJ  converged  iter  duration_s  release_s  open_s  gap_depth_%%  gap_length_s  "
        "clutch_energy_kJ  T_out_before_nm  cost\n");
    const auto front = opt::sweep_front(fat, start, o.weights, settings, o.energy_weights);
    for (const auto& p : front) {
      const auto& r = p.result;
      if (!r.report.converged) ++failures;
      std::printf(
          "    %6.3f  %9s  %4d  %10.3f  %9.3f  %6.3f  %11.1f  %12.3f  %16.2f  %15.1f  %.4f\n",
          p.energy_weight_per_kj, r.report.converged ? "yes" : "NO", r.report.iterations,
          r.duration_s, r.unload_s + r.release_s, r.open_s, r.gap_depth_pct, r.gap_length_s,
          r.clutch_energy_j / 1000.0, r.T_out_before_nm, r.cost);
    }

    std::optional<opt::UpshiftResult> least_energy;
    std::optional<opt::LeastGap> least_gap;
    const opt::StrategyShift* amt = nullptr;
    for (const auto& [name, s] : c.strategies) {
      if (name == "amt_baseline") amt = &s;
    }
    if (!o.no_bounds) {
      least_energy = opt::least_energy_for_gap(fat, start, settings, o.gap_limit_pct / 100.0);
      if (least_energy->report.converged) {
        std::printf(
            "  least clutch energy for a gap <= %.0f %%: %.2f kJ (gap %.1f %% between the nodes, "
            "%.3f s)\n",
            o.gap_limit_pct, least_energy->clutch_energy_j / 1000.0, least_energy->gap_depth_pct,
            least_energy->duration_s);
      } else {
        std::printf("  least clutch energy for a gap <= %.0f %%: none (not within the limits)\n",
                    o.gap_limit_pct);
      }
      if (amt != nullptr) {
        least_gap = opt::least_gap_for_energy(fat, start, settings, amt->record.clutch_energy_j);
        if (least_gap->found) {
          std::printf(
              "  least gap depth at the AMT baseline's %.2f kJ: %.1f %% (%.2f kJ, %.3f s; %d "
              "solves)\n",
              amt->record.clutch_energy_j / 1000.0, least_gap->optimum.gap_depth_pct,
              least_gap->optimum.clutch_energy_j / 1000.0, least_gap->optimum.duration_s,
              least_gap->solves);
        } else {
          std::printf("  least gap depth at the AMT baseline's %.2f kJ: none\n",
                      amt->record.clutch_energy_j / 1000.0);
        }
      }
    }

    if (!c.strategies.empty()) {
      std::printf(
          "  strategies: duration_s  gap_depth_%%  gap_length_s  clutch_energy_kJ  "
          "peak_jerk_m_s3  nearest w_E  cost over optimum_%%\n");
      for (const auto& [name, s] : c.strategies) {
        const opt::NearestPoint n = opt::nearest_on_front(s.terms, front, o.weights);
        ReportRow row{c.scenario, c.label, name, s.record, n, std::nullopt};
        if (!o.no_bounds) {
          // The front's least energy for the strategy's own gap (at least 1 %: a gap of
          // nothing at all holds the torque at every node, which may not be reachable).
          const auto bound = opt::least_energy_for_gap(
              fat, start, settings, std::max(0.01, s.record.torque_gap_depth_pct / 100.0));
          if (bound.report.converged) row.least_energy_j = bound.clutch_energy_j;
        }
        report.push_back(row);
        std::printf("    %-12s %10.3f  %11.1f  %12.3f  %16.2f  %14.1f  %11.3f  %19.1f\n",
                    name.c_str(), s.record.end_s - s.record.start_s, s.record.torque_gap_depth_pct,
                    s.record.torque_gap_length_s, s.record.clutch_energy_j / 1000.0,
                    s.record.peak_jerk_m_s3, n.energy_weight_per_kj, n.cost_excess_pct);
      }
    }

    if (!o.csv_dir.empty()) {
      const std::string base = o.csv_dir + "/";
      std::ofstream out(base + "front_" + c.label + ".csv");
      out << "kind,energy_weight_per_kj,converged,duration_s,gap_depth_pct,gap_length_s,"
             "clutch_energy_kj,cost\n";
      for (const auto& p : front) {
        const auto& r = p.result;
        out << "weighted," << p.energy_weight_per_kj << ',' << (r.report.converged ? 1 : 0) << ','
            << r.duration_s << ',' << r.gap_depth_pct << ',' << r.gap_length_s << ','
            << r.clutch_energy_j / 1000.0 << ',' << r.cost << '\n';
        std::ostringstream name;
        name << base << "upshift_" << c.label << "_wE_" << p.energy_weight_per_kj << ".csv";
        write_trajectory(name.str(), r);
      }
      if (least_energy && least_energy->report.converged) {
        const auto& r = *least_energy;
        out << "least_energy_for_gap," << o.gap_limit_pct << ",1," << r.duration_s << ','
            << r.gap_depth_pct << ',' << r.gap_length_s << ',' << r.clutch_energy_j / 1000.0 << ','
            << r.cost << '\n';
        write_trajectory(base + "upshift_" + c.label + "_least_energy.csv", r);
      }
      if (least_gap && least_gap->found) {
        const auto& r = least_gap->optimum;
        out << "least_gap_for_energy," << amt->record.clutch_energy_j / 1000.0 << ",1,"
            << r.duration_s << ',' << r.gap_depth_pct << ',' << r.gap_length_s << ','
            << r.clutch_energy_j / 1000.0 << ',' << r.cost << '\n';
      }
      std::ofstream points(base + "strategies_" + c.label + ".csv");
      points << "strategy,duration_s,gap_depth_pct,gap_length_s,clutch_energy_kj,peak_jerk_m_s3,"
                "nearest_energy_weight_per_kj,cost_over_optimum_pct\n";
      for (const auto& [name, s] : c.strategies) {
        const opt::NearestPoint n = opt::nearest_on_front(s.terms, front, o.weights);
        points << name << ',' << s.record.end_s - s.record.start_s << ','
               << s.record.torque_gap_depth_pct << ',' << s.record.torque_gap_length_s << ','
               << s.record.clutch_energy_j / 1000.0 << ',' << s.record.peak_jerk_m_s3 << ','
               << n.energy_weight_per_kj << ',' << n.cost_excess_pct << '\n';
      }
    }
  }
  if (!report.empty()) print_report(report);
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flyshift-optimal: optimal-control bound of the FAT's up shifts"};
  app.require_subcommand(1);
  CLI::App* front = app.add_subcommand("front", "Pareto front of clutch energy against gap");
  FrontOptions o;
  front->add_option("--shift", o.shift, "1-2, 2-3, 3-4 or all")
      ->check(CLI::IsMember({"1-2", "2-3", "3-4", "all"}));
  front
      ->add_option("--scenario", o.scenario_paths,
                   "closed-loop scenarios whose up shifts to bound (repeat or comma-separate)")
      ->check(CLI::ExistingFile)
      ->delimiter(',');
  front->add_option("--t-end", o.t_end_s, "the scenarios' simulated time, s")
      ->check(CLI::PositiveNumber);
  front
      ->add_option("--strategies", o.strategies,
                   "strategies to run and place (max_power, min_slip, comfort, amt_baseline)")
      ->delimiter(',');
  front->add_option("--energy-weights", o.energy_weights, "w_E per kJ, ascending")->delimiter(',');
  front->add_option("--w-time", o.weights.time_per_s, "w_t per s")->check(CLI::NonNegativeNumber);
  front->add_option("--w-gap", o.weights.gap, "w_gap")->check(CLI::NonNegativeNumber);
  front->add_option("--w-jerk", o.weights.jerk, "w_jerk")->check(CLI::NonNegativeNumber);
  front->add_option("--gap-limit-pct", o.gap_limit_pct, "gap depth of the least-energy bound, %")
      ->check(CLI::Range(0.0, 100.0));
  front->add_flag("--no-bounds", o.no_bounds, "the weighted-sum front only");
  front->add_flag("--pre-release", o.pre_release,
                  "the clutch starts at the torque it carries, not at its hold capacity");
  front->add_option("--intervals", o.intervals, "shooting intervals per phase")
      ->check(CLI::Range(4, 60));
  front->add_option("--csv", o.csv_dir, "directory for the fronts and the optimal trajectories");
  front->add_flag("--verbose", o.verbose, "the solver's iterations on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what());
  }
  for (std::size_t i = 0; i < o.energy_weights.size(); ++i) {
    if (!(o.energy_weights[i] >= 0.0)) return usage_error("--energy-weights: a weight is negative");
    if (i > 0 && o.energy_weights[i] <= o.energy_weights[i - 1]) {
      return usage_error("--energy-weights: the weights must ascend");
    }
  }
  if (o.strategies.empty()) return usage_error("--strategies: give at least one");
  if (!o.csv_dir.empty() && !std::filesystem::is_directory(o.csv_dir)) {
    return usage_error("--csv: '" + o.csv_dir + "' is not a directory");
  }
  return run_front(o);
}
