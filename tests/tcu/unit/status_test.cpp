// The Linux target's statistics and status lines: the latency histogram's percentiles and
// the event log's lines on mode, fault and gear changes.
#include "flyshift/tcu_linux/status.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "flyshift/tcu_linux/latency_histogram.hpp"

namespace {

namespace firmware = flyshift::firmware;
namespace tcu_linux = flyshift::tcu_linux;

TEST(LatencyHistogram, EmptyReportsZeros) {
  const tcu_linux::LatencyHistogram h;
  EXPECT_EQ(h.count(), 0U);
  EXPECT_EQ(h.min_ns(), 0);
  EXPECT_EQ(h.max_ns(), 0);
  EXPECT_EQ(h.percentile_ns(0.5), 0);
}

TEST(LatencyHistogram, PercentilesAtMicrosecondResolution) {
  tcu_linux::LatencyHistogram h(1000);
  for (int i = 1; i <= 100; ++i)
    h.add(i * 1000 + 500);  // 1.5 us ... 100.5 us
  EXPECT_EQ(h.count(), 100U);
  EXPECT_EQ(h.min_ns(), 1500);
  EXPECT_EQ(h.max_ns(), 100500);
  EXPECT_EQ(h.percentile_ns(0.5), 51000);    // the 50th sample (50.5 us) lies in [50, 51) us
  EXPECT_EQ(h.percentile_ns(0.99), 100000);  // the 99th (99.5 us)
  EXPECT_EQ(h.percentile_ns(1.0), 100500);   // never beyond the largest sample
  EXPECT_EQ(h.percentile_ns(0.0), 2000);     // at least one sample
}

TEST(LatencyHistogram, OverflowAndNegativeSamples) {
  tcu_linux::LatencyHistogram h(10);  // bins up to 10 us
  h.add(-300);                        // a clock step back: counted in the first bin
  h.add(5'000);
  h.add(50'000'000);
  EXPECT_EQ(h.overflow(), 1U);
  EXPECT_EQ(h.min_ns(), -300);
  EXPECT_EQ(h.max_ns(), 50'000'000);
  EXPECT_EQ(h.percentile_ns(0.34), 6000);
  EXPECT_EQ(h.percentile_ns(0.99), 50'000'000);  // in the overflow: the maximum
}

TEST(Status, NamesAreTheDbcValueTables) {
  EXPECT_STREQ(tcu_linux::shift_phase_name(firmware::ShiftPhase::ratio_change), "RatioChange");
  EXPECT_STREQ(tcu_linux::shift_phase_name(firmware::ShiftPhase::abort), "Abort");
  EXPECT_STREQ(tcu_linux::fault_code_name(0), "None");
  EXPECT_STREQ(tcu_linux::fault_code_name(257), "EcuMessageLost");
  EXPECT_STREQ(tcu_linux::fault_code_name(1539), "ObserverDivergence");
  EXPECT_STREQ(tcu_linux::fault_code_name(4242), "Unknown");
}

TEST(Status, LineWithAndWithoutFaults) {
  firmware::TcuDiagnostics<double> d{};
  d.mode = firmware::OperatingMode::normal;
  d.signals.engaged_gear = 3;
  tcu_linux::StatusText text{};
  tcu_linux::format_status(d, text);
  EXPECT_STREQ(text.data(), "mode Normal, gear 3, phase Drive, faults 0");
  d.mode = firmware::OperatingMode::limp_home;
  d.faults.count = 2;
  d.faults.active_code = 513;
  d.sequencer.phase = firmware::ShiftPhase::abort;
  tcu_linux::format_status(d, text);
  EXPECT_STREQ(text.data(),
               "mode LimpHome, gear 3, phase Abort, faults 2 (first: ClutchMessageLost 513)");
  d.bus_state = flyshift::hal::BusState::kBusOff;
  tcu_linux::format_status(d, text);
  EXPECT_STREQ(text.data(),
               "mode LimpHome, gear 3, phase Abort, faults 2 (first: ClutchMessageLost 513), bus "
               "bus-off");
}

std::string read_all(std::FILE* file) {
  std::rewind(file);
  std::string text;
  for (int c = std::fgetc(file); c != EOF; c = std::fgetc(file))
    text += static_cast<char>(c);
  return text;
}

TEST(Status, EventLogPrintsChangesOnly) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  tcu_linux::EventLog log(file, true, true);
  firmware::TcuDiagnostics<double> d{};
  log.after_step(5'000'000'000, d, {});  // first: a line, time 0 (relative)
  log.after_step(5'001'000'000, d, {});  // nothing changed
  d.mode = firmware::OperatingMode::normal;
  log.after_step(5'002'000'000, d, {});
  d.signals.engaged_gear = 2;
  log.after_step(5'500'000'000, d, {});
  d.faults.active_code = 1281;
  d.faults.count = 1;
  log.after_step(6'000'000'000, d, {});
  d.bus_state = flyshift::hal::BusState::kRestarted;  // the controller's state alone changed
  log.after_step(6'100'000'000, d, {});
  d.bus_state = flyshift::hal::BusState::kErrorActive;
  d.sequencer.shift_in_progress = true;  // a shift aborts, and the abort ends
  d.sequencer.phase = firmware::ShiftPhase::abort;
  d.sequencer.last_abort = firmware::AbortCause::feedback_lost;
  log.after_step(6'200'000'000, d, {});
  log.after_step(6'201'000'000, d, {});
  d.sequencer.phase = firmware::ShiftPhase::gear_engage;
  log.after_step(6'300'000'000, d, {});
  EXPECT_EQ(read_all(file),
            "flyshift-tcu: t=0.000 s: mode Init, gear 0, phase Drive, faults 0\n"
            "flyshift-tcu: t=0.002 s: mode Normal, gear 0, phase Drive, faults 0\n"
            "flyshift-tcu: t=0.500 s: mode Normal, gear 2, phase Drive, faults 0\n"
            "flyshift-tcu: t=1.000 s: mode Normal, gear 2, phase Drive, faults 1 (first: "
            "DriverControlsLost 1281)\n"
            "flyshift-tcu: t=1.100 s: mode Normal, gear 2, phase Drive, faults 1 (first: "
            "DriverControlsLost 1281), bus restarted\n"
            "flyshift-tcu: t=1.200 s: mode Normal, gear 2, phase Abort, faults 1 (first: "
            "DriverControlsLost 1281), aborted: feedback_lost\n"
            "flyshift-tcu: t=1.300 s: mode Normal, gear 2, phase GearEngage, faults 1 (first: "
            "DriverControlsLost 1281)\n");
  std::fclose(file);
}

TEST(Status, DisabledEventLogPrintsNothing) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  tcu_linux::EventLog log(file, false, false);
  firmware::TcuDiagnostics<double> d{};
  log.after_step(0, d, {});
  d.mode = firmware::OperatingMode::normal;
  log.after_step(1'000'000, d, {});
  EXPECT_EQ(read_all(file), "");
  std::fclose(file);
}

}  // namespace
