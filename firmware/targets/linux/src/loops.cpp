#include "flyshift/tcu_linux/loops.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <array>
#include <cerrno>
#include <cstring>

namespace flyshift::tcu_linux {

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int signal_number) {
  g_stop_signal = signal_number;
}

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

std::int64_t monotonic_ns() {
  timespec now{};
  static_cast<void>(::clock_gettime(CLOCK_MONOTONIC, &now));
  return static_cast<std::int64_t>(now.tv_sec) * kNsPerSecond + now.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  return timespec{static_cast<time_t>(ns / kNsPerSecond), static_cast<long>(ns % kNsPerSecond)};
}

// Touches a generous stack so that its pages are mapped (and, after mlockall, locked) before
// the loop needs them.
[[gnu::noinline]] void prefault_stack() {
  std::array<unsigned char, std::size_t{256} * 1024> stack{};
  asm volatile("" : : "r"(stack.data()) : "memory");
}

std::string errno_text(int error_number) {
  return std::strerror(error_number);
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a signal ends the sleep it interrupts
  static_cast<void>(::sigaction(SIGINT, &action, nullptr));
  static_cast<void>(::sigaction(SIGTERM, &action, nullptr));
}

int stop_signal() {
  return static_cast<int>(g_stop_signal);
}

std::vector<std::string> prepare_realtime(int priority) {
  std::vector<std::string> warnings;
  // The default slack of a normal thread (50 us) would add to every wake-up.
  if (::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) != 0) {
    warnings.push_back("prctl(PR_SET_TIMERSLACK) failed (" + errno_text(errno) + ")");
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    warnings.push_back("mlockall failed (" + errno_text(errno) +
                       "): page faults may delay steps; run as root or with CAP_IPC_LOCK and "
                       "a large enough RLIMIT_MEMLOCK");
  }
  prefault_stack();
  if (priority > 0) {
    sched_param parameters{};
    parameters.sched_priority = priority;
    if (::sched_setscheduler(0, SCHED_FIFO, &parameters) != 0) {
      warnings.push_back("SCHED_FIFO priority " + std::to_string(priority) + " refused (" +
                         errno_text(errno) +
                         "): running with the normal scheduler; run as root or with "
                         "CAP_SYS_NICE / an RLIMIT_RTPRIO");
    }
  }
  return warnings;
}

void run_realtime(RealtimeStepper& stepper, const RealtimeOptions& options,
                  RealtimeReport& report) {
  const std::int64_t period = options.period_ns;
  const std::int64_t first = monotonic_ns() + period;
  std::int64_t deadline = first;
  while (stop_signal() == 0) {
    const timespec wake = to_timespec(deadline);
    const int slept = ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr);
    if (slept == EINTR) continue;  // a signal: stop, or sleep again
    const std::int64_t woke = monotonic_ns();
    report.lateness.add(woke - deadline);

    // At the time it woke, not the deadline: the frames read now arrived up to then, and the
    // firmware's timeouts and step-timing check see the real time.
    stepper.step(woke);
    ++report.steps;

    const std::int64_t done = monotonic_ns();
    report.step_time.add(done - woke);
    report.run_ns = done - first;
    if (options.duration_ns > 0 && deadline + period - first >= options.duration_ns) break;
    deadline += period;
    if (done > deadline) {
      ++report.deadline_misses;
      // Run the next step at once, late; only periods wholly gone are skipped.
      while (done >= deadline + period) {
        deadline += period;
        ++report.skipped_periods;
      }
    }
  }
}

LockstepEnd run_lockstep(LockstepSession& session, const LockstepOptions& options) {
  // SIGINT and SIGTERM are blocked except inside ppoll, so a stop request cannot slip in
  // between the check and the wait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigset_t original;
  static_cast<void>(::pthread_sigmask(SIG_BLOCK, &stop_signals, &original));
  sigset_t during_wait = original;
  sigdelset(&during_wait, SIGINT);
  sigdelset(&during_wait, SIGTERM);

  LockstepEnd end = LockstepEnd::stopped;
  std::int64_t last_tick_ns = 0;
  // Frames that came before the process was waiting are served first.
  bool serve = true;
  for (;;) {
    if (stop_signal() != 0) {
      end = LockstepEnd::stopped;
      break;
    }
    if (serve && session.service() > 0) {
      last_tick_ns = monotonic_ns();
      if (options.duration_ns > 0 && session.last_step_ns() >= options.duration_ns) {
        end = LockstepEnd::duration;
        break;
      }
    }
    timespec timeout{};
    const timespec* wait = nullptr;  // before the first tick: wait as long as it takes
    if (session.seen_tick()) {
      const std::int64_t left = last_tick_ns + options.timeout_ns - monotonic_ns();
      if (left <= 0) {
        end = LockstepEnd::timed_out;
        break;
      }
      timeout = to_timespec(left);
      wait = &timeout;
    }
    pollfd readable{options.wait_fd, POLLIN, 0};
    const int ready = ::ppoll(&readable, 1, wait, &during_wait);
    if ((ready < 0 && errno != EINTR) || (ready > 0 && (readable.revents & POLLNVAL) != 0)) {
      end = LockstepEnd::poll_failed;
      break;
    }
    serve = ready > 0;
  }
  static_cast<void>(::pthread_sigmask(SIG_SETMASK, &original, nullptr));
  return end;
}

}  // namespace flyshift::tcu_linux
