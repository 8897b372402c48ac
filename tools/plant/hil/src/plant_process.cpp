#include "flyshift/plant/hil/plant_process.hpp"

#include <poll.h>
#include <sys/resource.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/can/flyshift_hil.hpp"
#include "flyshift/hal/candump_log.hpp"
#include "flyshift/hal/clock.hpp"
#include "flyshift/hal/socketcan_bus.hpp"
#include "flyshift/model/units.hpp"
#include "flyshift/plant/hil/seconds_text.hpp"
#include "flyshift/plant/hil/tcu_monitor.hpp"
#include "flyshift/plant/hil/wire_invariants.hpp"
#include "flyshift/sim/trajectory_csv.hpp"

namespace flyshift::plant::hil {

namespace {

using hal::kNsPerMs;
constexpr long long kFlushEverySteps = 100;
constexpr std::int64_t kStatusIntervalNs = 100 * kNsPerMs;
constexpr long long kLatenessSampleSteps = 8;
constexpr double kRadSPerRpm = 3.14159265358979323846 / 30.0;

std::int64_t clock_ns(clockid_t clock) {
  timespec t{};
  ::clock_gettime(clock, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

void say_error(const std::string& message) {
  std::cerr << "flyshift-plant: error: " << message << '\n';
}

// The candump -L recording of the bus.
class BusLog {
 public:
  [[nodiscard]] bool open(const std::string& path, const std::string& interface,
                          std::string& error) {
    if (path.empty()) return true;
    file_ = std::make_unique<std::ofstream>(path, std::ios::binary | std::ios::trunc);
    if (!*file_) {
      error = path + ": cannot create the candump log: " + std::strerror(errno);
      file_.reset();
      return false;
    }
    writer_ = std::make_unique<hal::CandumpWriter>(*file_);
    interface_ = interface;
    return true;
  }
  void write(hal::CanFrame frame, std::int64_t timestamp_ns) {
    if (!writer_) return;
    frame.timestamp_ns = timestamp_ns;
    if (!writer_->write(frame, interface_)) failed_ = true;
  }
  void drops(std::uint64_t dropped, std::uint64_t total) {
    if (writer_ && !writer_->write_drop_count(dropped, interface_, total)) failed_ = true;
  }
  void flush() {
    if (file_ && !file_->flush()) failed_ = true;
  }
  ~BusLog() { flush(); }
  BusLog() = default;
  BusLog(const BusLog&) = delete;
  BusLog& operator=(const BusLog&) = delete;
  BusLog(BusLog&&) = delete;
  BusLog& operator=(BusLog&&) = delete;

  [[nodiscard]] bool failed() const { return failed_; }

 private:
  std::unique_ptr<std::ofstream> file_;
  std::unique_ptr<hal::CandumpWriter> writer_;
  std::string interface_;
  bool failed_ = false;
};

// p50 / p99 / max of a sample set, in microseconds.
struct Percentiles {
  double p50_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
};
Percentiles percentiles(std::vector<std::int64_t> samples) {
  Percentiles p;
  if (samples.empty()) return p;
  std::sort(samples.begin(), samples.end());
  const auto at = [&](std::size_t permille) {
    return static_cast<double>(
               samples[std::min(samples.size() - 1, samples.size() * permille / 1000)]) *
           1e-3;
  };
  p.p50_us = at(500);
  p.p99_us = at(990);
  p.max_us = static_cast<double>(samples.back()) * 1e-3;
  return p;
}

std::string tcu_columns() {
  return "tcu_mode,shift_phase,target_gear,clutch_target_nm,engine_request_nm,observer_w_f_rad_s,"
         "observer_grade_pct,observer_T_cl_nm,observer_T_l_nm";
}

// flyshift-sim closed-loop's TCU columns, from what the TCU sent (quantised as on the wire).
std::string tcu_row(const TcuWireState& s) {
  std::array<char, 256> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%d,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g", s.mode,
                s.phase, s.gear_target, s.clutch_capacity_target_nm,
                s.engine_mode == 0 ? -1.0 : s.engine_request_nm, s.flywheel_speed_rpm * kRadSPerRpm,
                s.road_grade_pct, s.clutch_torque_nm, s.road_load_nm);
  return buffer.data();
}

class Runner {
 public:
  Runner(const scenario::Scenario& scenario, sim::VehicleSide& vehicle,
         const firmware::Calibration<double>& calibration, const PlantProcessOptions& options,
         const volatile std::sig_atomic_t& stop)
      : vehicle_(vehicle),
        options_(options),
        stop_(stop),
        faults_(options.faults),
        invariants_({calibration.clutch_open_threshold_nm,
                     calibration.clutch_open_threshold_nm + 0.5, calibration.lockup_slip_rpm, 2.0,
                     calibration.engine_request_min_nm, calibration.engine_request_max_nm},
                    options.lockstep) {
    csv_every_ = std::max(1LL, std::llround(scenario.output_interval_s /
                                            (static_cast<double>(vehicle.step_ns()) * 1e-9)));
    const bool tty = ::isatty(STDERR_FILENO) == 1;
    show_status_ = options.status == StatusLine::always ||
                   (options.status == StatusLine::automatic && tty && !options.quiet);
  }

  int run() {
    if (int status = open(); status != kExitOk) return status;
    int status = options_.lockstep ? lockstep() : real_time();
    invariants_.finish();
    log_.flush();
    if (show_status_) std::fputs("\r\033[K", stderr);
    if (!options_.csv_path.empty()) {
      std::string error;
      if (status == kExitOk || status == kExitViolations || status == kExitInterrupted) {
        if (!csv_.commit(error)) {
          say_error(error);
          status = kExitSetup;
        }
      }
    }
    if (log_.failed()) {
      say_error(options_.record_path + ": writing the candump log failed");
      if (status == kExitOk) status = kExitSetup;
    }
    if (!options_.quiet) report(status);
    if (status == kExitOk && invariants_.report().violations > 0) status = kExitViolations;
    return status;
  }

 private:
  int open() {
    hal::SocketCanOptions bus_options{};
    bus_options.receive_buffer_bytes = 1 << 20;  // real time: a late plant must not drop
    if (bus_.open(options_.interface, bus_options) != hal::OpenStatus::kOk) {
      say_error(bus_.last_error());
      return kExitSetup;
    }
    std::string error;
    if (!log_.open(options_.record_path, options_.interface, error)) {
      say_error(error);
      return kExitSetup;
    }
    if (!options_.csv_path.empty() && !csv_.open(options_.csv_path, error, tcu_columns())) {
      say_error(error);
      return kExitSetup;
    }
    if (options_.lockstep) {
      const std::int64_t period_us = vehicle_.step_ns() / 1000;
      if (period_us * 1000 != vehicle_.step_ns() || period_us < 1 || period_us > 65535) {
        say_error("lockstep: the control step (" + std::to_string(vehicle_.step_ns()) +
                  " ns) must be a whole number of microseconds, 1 to 65535 (HIL_Tick)");
        return kExitSetup;
      }
    }
    return kExitOk;
  }

  // The fault switches in force at now_ns.
  void apply_faults(std::int64_t now_ns) {
    if (!faults_.changes_at(now_ns) && faults_applied_) return;
    VehicleFaults faults = faults_.faults_at(now_ns);
    if (options_.external_driver) faults.messages[can::DRV_DriverControls::kFrameId].drop = true;
    vehicle_.adapter().set_faults(faults);
    faults_applied_ = true;
  }

  // Sends the vehicle frames of the step; false when the bus refused one.
  bool send_vehicle_frames(std::int64_t now_ns, std::int64_t log_timestamp_ns) {
    vehicle_frames_.clear();
    vehicle_.transmit(now_ns, vehicle_frames_);
    for (const hal::CanFrame& frame : vehicle_frames_) {
      const hal::SendStatus status = bus_.send(frame);
      if (status != hal::SendStatus::kSent) {
        ++tx_failures_;
        if (tx_failures_ == 1) send_error_ = bus_.last_error();
        continue;
      }
      ++tx_frames_;
      delivered_.push_back(frame);
      log_.write(frame, log_timestamp_ns);
    }
    return tx_failures_ == 0;
  }

  // A frame from another node (the TCU, a tester) at step now_ns.
  void take(const hal::CanFrame& frame, std::int64_t now_ns, std::int64_t log_timestamp_ns) {
    log_.write(frame, log_timestamp_ns);
    if (frame.is_error()) {
      ++error_frames_;
      return;
    }
    if (TcuMonitor::is_tcu_frame(frame)) {
      if (monitor_.observe(now_ns, frame)) status_seen_ = true;
      tcu_frames_.push_back(frame);
    } else {
      ++foreign_frames_;
      delivered_.push_back(frame);  // a tester's frames reach the TCU as well
    }
    vehicle_.receive(now_ns, frame);
  }

  void after_step(long long k, std::int64_t now_ns) {
    invariants_.step(now_ns, delivered_, tcu_frames_, vehicle_.output(), status_seen_,
                     monitor_.state().mode);
    delivered_.clear();
    tcu_frames_.clear();
    status_seen_ = false;
    if (!options_.csv_path.empty() && k % csv_every_ == 0) {
      csv_.write(vehicle_.output(), vehicle_.inputs(), tcu_row(monitor_.state()));
    }
    if (k % kFlushEverySteps == 0) {
      const std::uint64_t dropped = bus_.counters().rx_dropped;
      if (dropped > rx_dropped_) {
        log_.drops(dropped - rx_dropped_, dropped);
        rx_dropped_ = dropped;
      }
      log_.flush();
    }
    steps_ = k + 1;
    if (show_status_ && (!options_.lockstep || k % 16 == 0)) {
      const std::int64_t wall = clock_ns(CLOCK_MONOTONIC);
      if (wall - last_status_ns_ >= kStatusIntervalNs) {
        last_status_ns_ = wall;
        print_status(now_ns);
      }
    }
  }

  void print_status(std::int64_t now_ns) {
    const model::PlantOutput& out = vehicle_.output();
    const TcuWireState& s = monitor_.state();
    std::string tcu = "-";
    if (s.status_seen) {
      tcu = std::string(mode_name(s.mode)) + " " + std::string(phase_name(s.phase));
      if (s.gear_target != s.gear_current) {
        tcu += ' ';
        tcu += std::to_string(s.gear_current);
        tcu += "->";
        tcu += std::to_string(s.gear_target);
      }
    }
    std::array<char, 200> line{};
    std::snprintf(
        line.data(), line.size(), "\r\033[Kt %7.3f s  v %6.1f km/h  gear %d  TCU %s  [%s]",
        static_cast<double>(now_ns) * 1e-9, model::m_s_to_kmh(out.truth.v_m_s),
        out.truth.mechanical_gear, tcu.c_str(), options_.lockstep ? "lockstep" : "real time");
    std::fputs(line.data(), stderr);
    std::fflush(stderr);
  }

  // ---- lockstep ------------------------------------------------------------------------

  int lockstep() {
    const auto period_us = static_cast<std::uint16_t>(vehicle_.step_ns() / 1000);
    const int timeout_ms =
        static_cast<int>(std::max<std::int64_t>(1, options_.tick_timeout_ns / kNsPerMs));
    const std::int64_t started = clock_ns(CLOCK_MONOTONIC);
    for (long long k = 0; k < vehicle_.step_count(); ++k) {
      if (stop_ != 0) return finish_wall(started, kExitInterrupted);
      const std::int64_t now_ns = static_cast<std::int64_t>(k) * vehicle_.step_ns();
      apply_faults(now_ns);
      if (!send_vehicle_frames(now_ns, now_ns)) {
        say_error("lockstep: sending a vehicle frame failed at step " + std::to_string(k) + ": " +
                  send_error_);
        return finish_wall(started, kExitTcu);
      }
      can::hil::HIL_Tick::Raw tick{static_cast<std::uint32_t>(k), period_us};
      hal::CanFrame frame{};
      frame.id = can::hil::HIL_Tick::kFrameId;
      frame.length = static_cast<std::uint8_t>(can::hil::HIL_Tick::kLengthBytes);
      static_cast<void>(can::hil::HIL_Tick::pack(tick, frame.payload()));
      if (bus_.send(frame) != hal::SendStatus::kSent) {
        say_error("lockstep: sending HIL_Tick failed at step " + std::to_string(k) + ": " +
                  bus_.last_error());
        return finish_wall(started, kExitTcu);
      }
      log_.write(frame, now_ns);
      if (int status = await_ack(k, now_ns, timeout_ms); status != kExitOk) {
        return finish_wall(started, status);
      }
      const bool go_on = vehicle_.advance(now_ns);
      after_step(k, now_ns);
      if (!go_on) break;
    }
    return finish_wall(started, kExitOk);
  }

  int finish_wall(std::int64_t started, int status) {
    wall_ns_ = clock_ns(CLOCK_MONOTONIC) - started;
    return status;
  }

  // Collects the TCU's frames of step k until its HIL_TickAck.
  int await_ack(long long k, std::int64_t now_ns, int timeout_ms) {
    hal::CanFrame frame{};
    for (;;) {
      pollfd readable{bus_.native_handle(), POLLIN, 0};
      const int ready = ::poll(&readable, 1, timeout_ms);
      // A stop request (SIGINT, SIGTERM) ends the run after this step: its tick is out, so
      // the step's frames up to the ack still go into the log (the run loop stops before the
      // next tick), and the recording ends complete. The timeout bounds the wait as ever.
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) return ack_timeout(k, now_ns, timeout_ms);
      for (;;) {
        const hal::ReceiveStatus status = bus_.receive(frame);
        if (status == hal::ReceiveStatus::kEmpty) break;
        if (status == hal::ReceiveStatus::kIoError) {
          say_error("lockstep: receiving failed at step " + std::to_string(k) + ": " +
                    bus_.last_error());
          return kExitTcu;
        }
        if (!frame.is_error() && !frame.is_extended() &&
            frame.id == can::hil::HIL_TickAck::kFrameId) {
          log_.write(frame, now_ns);
          can::hil::HIL_TickAck::Raw ack{};
          if (!can::hil::HIL_TickAck::unpack(frame.payload(), ack).frame_done() ||
              ack.HilStepCounterEcho != static_cast<std::uint32_t>(k)) {
            say_error("lockstep: HIL_TickAck for step " + std::to_string(ack.HilStepCounterEcho) +
                      " while waiting for step " + std::to_string(k) +
                      " (another plant on the bus, or a TCU out of step)");
            return kExitTcu;
          }
          return kExitOk;
        }
        if (!frame.is_error() && !frame.is_extended() && frame.id == can::hil::HIL_Tick::kFrameId) {
          say_error("lockstep: another HIL_Tick on " + options_.interface +
                    ": a second plant simulator is running on this bus");
          return kExitTcu;
        }
        take(frame, now_ns, now_ns);
      }
    }
  }

  int ack_timeout(long long k, std::int64_t now_ns, int timeout_ms) {
    std::string message = "lockstep: no HIL_TickAck for step " + std::to_string(k) +
                          " (t = " + seconds_text(now_ns) + ") within " +
                          std::to_string(timeout_ms) + " ms";
    if (monitor_.frames() == 0) {
      message += "; no TCU frame ever came: is flyshift-tcu running with --lockstep on " +
                 options_.interface + "?";
    } else {
      std::int64_t last_ns = 0;
      for (const TcuMessageStats& s : monitor_.messages())
        if (s.seen) last_ns = std::max(last_ns, s.last_ns);
      message += "; the TCU's last frame came in step " +
                 std::to_string(last_ns / vehicle_.step_ns()) + " (t = " + seconds_text(last_ns) +
                 ")";
      std::string came;
      for (const hal::CanFrame& frame : tcu_frames_) {
        for (const TcuMessageStats& s : monitor_.messages()) {
          if (s.frame_id == frame.id) came += (came.empty() ? "" : ", ") + std::string(s.name);
        }
      }
      message += "; TCU frames of this step: " + (came.empty() ? std::string("none") : came);
      const std::vector<std::string> missing = monitor_.overdue(now_ns, now_ns);
      std::string list;
      for (const std::string& m : missing)
        list += "\n    " + m;
      message += list.empty() ? std::string("; no TCU message was due in this step")
                              : "; due but not received:" + list;
    }
    say_error(message);
    return kExitTcu;
  }

  // ---- real time -----------------------------------------------------------------------

  // Steps on a periodic timerfd armed at the absolute time t0 with the period as interval:
  // one read() per step both waits and says how many deadlines passed (more than one: the
  // plant overslept). Every system call costs here: under User-Mode Linux one takes tens to
  // hundreds of microseconds, so the wake-up lateness is sampled (the clock is read) every
  // kLatenessSampleSteps steps only.
  int real_time() {
    const std::int64_t step = vehicle_.step_ns();
    const std::int64_t realtime_offset = clock_ns(CLOCK_REALTIME) - clock_ns(CLOCK_MONOTONIC);
    const std::int64_t t0 = clock_ns(CLOCK_MONOTONIC) + 20 * kNsPerMs;
    const int timer = ::timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC);
    if (timer < 0) {
      say_error(std::string("timerfd_create: ") + std::strerror(errno));
      return kExitSetup;
    }
    itimerspec arm{};
    arm.it_value = {static_cast<time_t>(t0 / 1'000'000'000), static_cast<long>(t0 % 1'000'000'000)};
    arm.it_interval = {static_cast<time_t>(step / 1'000'000'000),
                       static_cast<long>(step % 1'000'000'000)};
    if (::timerfd_settime(timer, TFD_TIMER_ABSTIME, &arm, nullptr) != 0) {
      say_error(std::string("timerfd_settime: ") + std::strerror(errno));
      ::close(timer);
      return kExitSetup;
    }
    const int status = real_time_loop(timer, t0, realtime_offset);
    ::close(timer);
    return finish_wall(t0, status);
  }

  int real_time_loop(int timer, std::int64_t t0, std::int64_t realtime_offset) {
    const std::int64_t step = vehicle_.step_ns();
    lateness_.reserve(
        static_cast<std::size_t>(std::max(0LL, vehicle_.step_count() / kLatenessSampleSteps + 1)));
    hal::CanFrame frame{};
    long long k = 0;           // the next step to run
    std::int64_t expired = 0;  // deadlines passed so far
    std::int64_t last_logged_ns = 0;
    while (k < vehicle_.step_count()) {
      if (stop_ != 0) return kExitInterrupted;
      std::uint64_t expirations = 0;
      const ssize_t got = ::read(timer, &expirations, sizeof expirations);
      if (got != static_cast<ssize_t>(sizeof expirations)) {
        if (got < 0 && errno == EINTR) continue;
        say_error(std::string("waiting for the step timer failed: ") + std::strerror(errno));
        return kExitSetup;
      }
      expired += static_cast<std::int64_t>(expirations);
      // This step runs for the latest deadline passed; the ones before it were overslept.
      const long long due = static_cast<long long>(expired) - 1;
      while (k < due && k < vehicle_.step_count()) {
        const std::int64_t skipped_ns = static_cast<std::int64_t>(k) * step;
        apply_faults(skipped_ns);
        const bool go_on = vehicle_.advance(skipped_ns);
        after_step(k, skipped_ns);
        ++skipped_steps_;
        ++k;
        if (!go_on) return kExitOk;
      }
      if (expirations > 1) ++deadline_misses_;
      if (k >= vehicle_.step_count()) break;
      const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * step;
      if (k % kLatenessSampleSteps == 0) lateness_.push_back(clock_ns(CLOCK_MONOTONIC) - deadline);
      const std::int64_t now_ns = static_cast<std::int64_t>(k) * step;
      for (;;) {
        const hal::ReceiveStatus status = bus_.receive(frame);
        if (status == hal::ReceiveStatus::kEmpty) break;
        if (status == hal::ReceiveStatus::kIoError) {
          say_error("receiving failed at step " + std::to_string(k) + ": " + bus_.last_error());
          return kExitSetup;
        }
        last_logged_ns = std::max(last_logged_ns, frame.timestamp_ns);
        take(frame, now_ns, frame.timestamp_ns);
      }
      apply_faults(now_ns);
      // Own frames: the step's deadline on CLOCK_REALTIME (they leave within the wake-up
      // lateness of it), never before the last frame logged.
      last_logged_ns = std::max(last_logged_ns + 1000, deadline + realtime_offset);
      static_cast<void>(send_vehicle_frames(now_ns, last_logged_ns));
      const bool go_on = vehicle_.advance(now_ns);
      after_step(k, now_ns);
      ++k;
      if (!go_on) break;
    }
    return kExitOk;
  }

  // ---- report --------------------------------------------------------------------------

  void report(int status) {
    std::cout << sim::format_summary(options_.title, vehicle_.summary());
    std::cout << monitor_.format_report();
    std::array<char, 512> line{};
    std::snprintf(line.data(), line.size(),
                  "  plant               : %lld steps of %lld us, %llu frames sent, %llu from "
                  "other nodes, %llu error frames, %llu refused by the bus, %llu lost in the "
                  "socket\n",
                  steps_, static_cast<long long>(vehicle_.step_ns() / 1000),
                  static_cast<unsigned long long>(tx_frames_),
                  static_cast<unsigned long long>(foreign_frames_),
                  static_cast<unsigned long long>(error_frames_),
                  static_cast<unsigned long long>(tx_failures_),
                  static_cast<unsigned long long>(rx_dropped_));
    std::cout << line.data();
    const double wall_s = static_cast<double>(wall_ns_) * 1e-9;
    const double sim_s =
        static_cast<double>(steps_) * static_cast<double>(vehicle_.step_ns()) * 1e-9;
    if (options_.lockstep) {
      std::snprintf(line.data(), line.size(),
                    "  lockstep            : %lld steps in %.2f s of wall time (%.0f steps/s, "
                    "%.2f x real time)\n",
                    steps_, wall_s, wall_s > 0.0 ? static_cast<double>(steps_) / wall_s : 0.0,
                    wall_s > 0.0 ? sim_s / wall_s : 0.0);
      std::cout << line.data();
    } else {
      const Percentiles p = percentiles(lateness_);
      std::snprintf(line.data(), line.size(),
                    "  real time           : wake-up lateness p50 %.0f us, p99 %.0f us, max "
                    "%.0f us (every %lldth step sampled, %zu samples); %llu wake-ups later "
                    "than a period (%llu steps integrated without frames)\n",
                    p.p50_us, p.p99_us, p.max_us, kLatenessSampleSteps, lateness_.size(),
                    static_cast<unsigned long long>(deadline_misses_),
                    static_cast<unsigned long long>(skipped_steps_));
      std::cout << line.data();
    }
    rusage usage{};
    if (::getrusage(RUSAGE_SELF, &usage) == 0 && steps_ > 0) {
      const double user_s = static_cast<double>(usage.ru_utime.tv_sec) +
                            static_cast<double>(usage.ru_utime.tv_usec) * 1e-6;
      const double system_s = static_cast<double>(usage.ru_stime.tv_sec) +
                              static_cast<double>(usage.ru_stime.tv_usec) * 1e-6;
      std::snprintf(line.data(), line.size(),
                    "  CPU                 : %.2f s user, %.2f s system (%.0f us a step)\n", user_s,
                    system_s, (user_s + system_s) * 1e6 / static_cast<double>(steps_));
      std::cout << line.data();
    }
    for (const FaultSpec& spec : faults_.specs()) {
      std::cout << "  fault injected      : " << spec.text << " (from "
                << seconds_text(spec.start_ns)
                << (spec.end_ns ? " to " + seconds_text(*spec.end_ns) : std::string()) << ")\n";
    }
    if (options_.external_driver) {
      std::cout << "  driver controls     : from another node on the bus (plant sends none)\n";
    }
    std::cout << invariants_.format_wire_view();
    std::cout << "  " << invariants_.report().format();
    if (!options_.record_path.empty()) {
      std::cout << "  candump log         : " << options_.record_path
                << (options_.lockstep ? " (timestamps: simulated time of the step)\n"
                                      : " (timestamps: kernel receive time, CLOCK_REALTIME)\n");
    }
    if (!options_.csv_path.empty())
      std::cout << "  trajectory          : " << options_.csv_path << '\n';
    if (status == kExitInterrupted) std::cout << "  interrupted         : stopped by a signal\n";
    std::cout.flush();
  }

  sim::VehicleSide& vehicle_;
  const PlantProcessOptions& options_;
  const volatile std::sig_atomic_t& stop_;
  FaultTimeline faults_;
  bool faults_applied_ = false;
  WireInvariants invariants_;
  TcuMonitor monitor_;
  hal::SocketCanBus bus_;
  BusLog log_;
  sim::TrajectoryCsv csv_;
  long long csv_every_ = 1;
  bool show_status_ = false;
  std::int64_t last_status_ns_ = 0;

  std::vector<hal::CanFrame> vehicle_frames_;
  std::vector<hal::CanFrame> delivered_;
  std::vector<hal::CanFrame> tcu_frames_;
  bool status_seen_ = false;

  long long steps_ = 0;
  std::uint64_t tx_frames_ = 0;
  std::uint64_t tx_failures_ = 0;
  std::string send_error_;
  std::uint64_t foreign_frames_ = 0;
  std::uint64_t error_frames_ = 0;
  std::uint64_t rx_dropped_ = 0;
  std::int64_t wall_ns_ = 0;
  std::vector<std::int64_t> lateness_;
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t skipped_steps_ = 0;
};

}  // namespace

int run_plant_process(const scenario::Scenario& scenario, sim::VehicleSide& vehicle,
                      const firmware::Calibration<double>& calibration,
                      const PlantProcessOptions& options, const volatile std::sig_atomic_t& stop) {
  Runner runner(scenario, vehicle, calibration, options, stop);
  return runner.run();
}

}  // namespace flyshift::plant::hil
