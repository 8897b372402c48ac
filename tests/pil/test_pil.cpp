// PIL: the cross-built TCU under QEMU against the host build of the same TCU (float), on the
// inputs of the SIL up-shift run (tests/pil/CMakeLists.txt).
//
// Why the frames can be identical: both sides compute in IEEE single precision with
// round-to-nearest and the same operation order — no fused multiply-add (-ffp-contract=off on
// both, and x86-64 has no FMA without -mfma anyway), no x87 extended precision (x86-64 does
// float in SSE), denormals kept on both (the M4F's FPSCR resets with flush-to-zero off), and
// sqrt is correctly rounded on both (vsqrt.f32, sqrtss). The double arithmetic of the
// time conversions is soft-float on the target and SSE2 on the host, both IEEE.
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pil_host.hpp"
#include "support/run_command.hpp"

namespace flyshift::pil {
namespace {

// The whole up-shift manoeuvre: 40 s, the launch in I and the shifts I -> II -> III -> IV.
constexpr std::uint64_t kManoeuvreSteps = 40000;
constexpr int kQemuTimeoutS = 60;

std::string work_dir() {
  const std::string dir = std::string(FLYSHIFT_PIL_WORK_DIR) + "/pil-test";
  std::filesystem::create_directories(dir);
  return dir;
}

class Pil : public ::testing::Test {
 protected:
  // Recorded once for the suite's tests in this process.
  static void SetUpTestSuite() {
    std::string error;
    recorded_ok_ = record_vector(FLYSHIFT_UPSHIFT_SCENARIO, std::nullopt, vector_, error) &&
                   write_file(work_dir() + "/upshift.pilin", vector_.bytes, error);
    record_error_ = error;
  }

  static inline RecordedVector vector_;
  static inline bool recorded_ok_ = false;
  static inline std::string record_error_;
};

TEST_F(Pil, TheTargetSendsTheHostsFramesBitForBit) {
  ASSERT_TRUE(recorded_ok_) << record_error_;
  ASSERT_EQ(vector_.steps, kManoeuvreSteps);

  HostRun host;
  std::string error;
  ASSERT_TRUE(run_host(vector_.bytes, host, error)) << error;
  // The float TCU on the host makes the three shifts of the manoeuvre.
  EXPECT_EQ(host.shifts_completed, 3);

  const QemuRun target = run_qemu(FLYSHIFT_QEMU_ARM, FLYSHIFT_PIL_IMAGE,
                                  {"flyshift-pil", "upshift.pilin", "upshift.target.pilout"},
                                  work_dir(), kQemuTimeoutS);
  ASSERT_FALSE(target.timed_out) << "QEMU ran longer than " << kQemuTimeoutS << " s:\n"
                                 << target.console;
  ASSERT_EQ(target.exit_status, 0) << target.console;
  EXPECT_NE(target.console.find("flyshift-pil: " + std::to_string(kManoeuvreSteps) + " steps, " +
                                std::to_string(vector_.frames) + " frames in, " +
                                std::to_string(host.frames_sent) + " frames out"),
            std::string::npos)
      << target.console;

  std::vector<std::uint8_t> target_output;
  ASSERT_TRUE(read_file(work_dir() + "/upshift.target.pilout", target_output, error)) << error;
  ASSERT_TRUE(write_file(work_dir() + "/upshift.host.pilout", host.output, error)) << error;
  EXPECT_EQ(compare_outputs(host.output, target_output), "");
  EXPECT_EQ(target_output, host.output);
}

// The comparison itself, on a second of the manoeuvre: one changed bit is found and named.
TEST(PilComparison, SeesAChangedFrame) {
  RecordedVector vector;
  std::string error;
  ASSERT_TRUE(record_vector(FLYSHIFT_UPSHIFT_SCENARIO, 1.0, vector, error)) << error;
  HostRun host;
  ASSERT_TRUE(run_host(vector.bytes, host, error)) << error;
  std::vector<std::uint8_t> changed = host.output;
  // The first payload byte of step 0's first frame: magic 8, time 8, count 2, then the
  // frame's timestamp 8, id 4, flags 1, length 1.
  constexpr std::size_t kFirstPayloadByte = 8 + 8 + 2 + 8 + 4 + 1 + 1;
  changed.at(kFirstPayloadByte) ^= 0x01U;
  const std::string difference = compare_outputs(host.output, changed);
  EXPECT_NE(difference.find("1 of 1000 steps differ; the first: step 0 (t = 0 ns): frame 0"),
            std::string::npos)
      << difference;
  EXPECT_NE(compare_outputs(host.output, std::span(host.output).first(host.output.size() - 20)),
            "");
  EXPECT_EQ(compare_outputs(host.output, host.output), "");
}

TEST(PilImage, RefusesAnInputVectorWithoutItsHeader) {
  std::string error;
  const std::vector<std::uint8_t> garbage = {'n', 'o', 't', ' ', 'a', ' ',
                                             'v', 'e', 'c', 't', 'o', 'r'};
  ASSERT_TRUE(write_file(work_dir() + "/garbage.pilin", garbage, error)) << error;
  const QemuRun target =
      run_qemu(FLYSHIFT_QEMU_ARM, FLYSHIFT_PIL_IMAGE,
               {"flyshift-pil", "garbage.pilin", "garbage.pilout"}, work_dir(), kQemuTimeoutS);
  EXPECT_EQ(target.exit_status, 2) << target.console;
  EXPECT_NE(target.console.find("the input vector has no valid header"), std::string::npos)
      << target.console;
}

TEST(PilImage, RefusesAMissingInputFile) {
  const QemuRun target =
      run_qemu(FLYSHIFT_QEMU_ARM, FLYSHIFT_PIL_IMAGE,
               {"flyshift-pil", "no-such-file.pilin", "x.pilout"}, work_dir(), kQemuTimeoutS);
  EXPECT_EQ(target.exit_status, 3) << target.console;
  EXPECT_NE(target.console.find("cannot open no-such-file.pilin"), std::string::npos)
      << target.console;
}

// The linker proves that the firmware has no heap: an image that allocates does not link,
// and the error names the cause. (The probes are built on request only; one test builds
// both, so that no two builds run in the cross build directory at once.)
TEST(PilNoHeap, AnImageThatAllocatesDoesNotLink) {
  struct Probe {
    const char* target;
    const char* message;
  };
  for (const Probe& probe :
       {Probe{"flyshift-no-heap-probe-new",
              "undefined reference to "
              "`flyshift_error_the_firmware_has_no_heap_operator_new_is_used'"},
        Probe{"flyshift-no-heap-probe-malloc",
              "undefined reference to `flyshift_error_the_firmware_has_no_heap_malloc_is_used'"}}) {
    const test_support::CommandResult build = test_support::run_command(
        shell_quoted(FLYSHIFT_CMAKE),
        "--build " + shell_quoted(FLYSHIFT_CORTEX_M4F_DIR) + " --target " + probe.target);
    const int status = build.exit_code;
    const std::string& output = build.output;
    EXPECT_NE(status, 0) << probe.target << " linked:\n" << output;
    EXPECT_NE(output.find(probe.message), std::string::npos) << output;
  }
}

}  // namespace
}  // namespace flyshift::pil
