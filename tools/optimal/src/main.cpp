// flyshift-optimal: the optimal-control bound of the paper's up shifts (issue 14, item 1).
//
//   flyshift-optimal front [--shift 1-2|2-3|all] [--energy-weights a,b,...] [--w-time W]
//                          [--w-gap W] [--w-jerk W] [--intervals N] [--csv DIR] [--verbose]
//
// For each shift, from the paper's shift point (5000 rpm, TVO 0.7, flat: paper_shift_point),
// it solves the up-shift problem for each clutch-energy weight (each from the same default
// guess: an interior point warm-started at a previous optimum starts against its bounds) and prints
// the front: clutch energy against gap depth and duration. Bad input: a message naming the option,
// exit status 2.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "flyshift/model/configuration.hpp"
#include "flyshift/optimal/upshift_problem.hpp"

namespace {

constexpr int kUsageError = 2;

int usage_error(const std::string& message) {
  std::cerr << "flyshift-optimal: error: " << message << '\n';
  return kUsageError;
}

void write_csv(const std::string& path, const flyshift::optimal::UpshiftResult& r) {
  std::ofstream out(path);
  out << "t_s,phase,w_e_rad_s,w_l_rad_s,w_f_rad_s,T_e_nm,T_cl_nm,T_out_nm,slip_rad_s\n";
  for (const auto& s : r.samples) {
    out << s.t_s << ',' << s.phase << ',' << s.w_e_rad_s << ',' << s.w_l_rad_s << ',' << s.w_f_rad_s
        << ',' << s.T_e_nm << ',' << s.T_cl_nm << ',' << s.T_out_nm << ',' << s.slip_rad_s << '\n';
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flyshift-optimal: optimal-control bound of the FAT's up shifts"};
  app.require_subcommand(1);
  CLI::App* front = app.add_subcommand("front", "Pareto front of clutch energy against gap");
  std::string shift = "all";
  std::vector<double> energy_weights{0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0};
  flyshift::optimal::UpshiftWeights weights;
  int intervals = 16;
  std::string csv_dir;
  bool verbose = false;
  front->add_option("--shift", shift, "1-2, 2-3 or all")
      ->check(CLI::IsMember({"1-2", "2-3", "all"}));
  front->add_option("--energy-weights", energy_weights, "w_E per kJ, ascending")->delimiter(',');
  front->add_option("--w-time", weights.time_per_s, "w_t per s")->check(CLI::NonNegativeNumber);
  front->add_option("--w-gap", weights.gap, "w_gap")->check(CLI::NonNegativeNumber);
  front->add_option("--w-jerk", weights.jerk, "w_jerk")->check(CLI::NonNegativeNumber);
  front->add_option("--intervals", intervals, "shooting intervals per phase")
      ->check(CLI::Range(4, 60));
  front->add_option("--csv", csv_dir, "directory for the optimal trajectories");
  front->add_flag("--verbose", verbose, "the solver's iterations on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what());
  }
  for (std::size_t i = 0; i < energy_weights.size(); ++i) {
    if (!(energy_weights[i] >= 0.0)) return usage_error("--energy-weights: a weight is negative");
    if (i > 0 && energy_weights[i] <= energy_weights[i - 1]) {
      return usage_error("--energy-weights: the weights must ascend");
    }
  }
  if (!csv_dir.empty() && !std::filesystem::is_directory(csv_dir)) {
    return usage_error("--csv: '" + csv_dir + "' is not a directory");
  }

  const auto config = flyshift::model::fat_configuration();
  std::vector<int> from_gears;
  if (shift == "1-2" || shift == "all") from_gears.push_back(1);
  if (shift == "2-3" || shift == "all") from_gears.push_back(2);
  int failures = 0;
  for (const int from : from_gears) {
    flyshift::optimal::UpshiftSettings settings;
    settings.intervals_per_phase = intervals;
    settings.solver.verbose = verbose;
    const auto start = flyshift::optimal::paper_shift_point(config, from);
    std::printf("shift %d-%d from %.0f rpm, T_e %.1f N m (w_t %.3g, w_gap %.3g, w_jerk %.3g)\n",
                from, from + 1, start.w_e_rad_s * 30.0 / 3.14159265358979, start.T_e_nm,
                weights.time_per_s, weights.gap, weights.jerk);
    std::printf(
        "  w_E/kJ  converged  iter  duration_s  open_s  gap_depth_%%  gap_length_s  "
        "clutch_energy_kJ  T_out_before_nm  cost\n");
    for (const double w_E : energy_weights) {
      auto w = weights;
      w.energy_per_kj = w_E;
      const flyshift::optimal::UpshiftProblem problem(config, start, w, settings);
      const auto r = problem.solve();
      if (!r.report.converged) ++failures;
      std::printf("  %6.3f  %9s  %4d  %10.3f  %6.3f  %11.1f  %12.3f  %16.2f  %15.1f  %.4f\n", w_E,
                  r.report.converged ? "yes" : "NO", r.report.iterations, r.duration_s, r.open_s,
                  r.gap_depth_pct, r.gap_length_s, r.clutch_energy_j / 1000.0, r.T_out_before_nm,
                  r.cost);
      if (!csv_dir.empty()) {
        std::ostringstream name;
        name << csv_dir << "/upshift_" << from << '-' << from + 1 << "_wE_" << w_E << ".csv";
        write_csv(name.str(), r);
      }
    }
  }
  return failures == 0 ? 0 : 1;
}
