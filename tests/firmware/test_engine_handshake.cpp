// The engine-intervention handshake (engine_handshake.hpp) as a unit: every state and
// transition, the torque limits, and the acknowledgement deadline on the step's time - a
// withdrawn acknowledgement ends the intervention too, and late steps do not stretch it.
#include <gtest/gtest.h>

#include <cstdint>

#include "flyshift/firmware/engine_handshake.hpp"
#include "flyshift/firmware/fixed_point.hpp"

namespace flyshift::firmware {
namespace {

constexpr std::int64_t kMs = 1'000'000;

template <typename Scalar>
class EngineHandshakeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    calibration_.ack_timeout_s = from_double<Scalar>(0.06);
    calibration_.engine_request_min_nm = from_double<Scalar>(-40.0);
    calibration_.engine_request_max_nm = from_double<Scalar>(180.0);
    handshake_.configure(calibration_);
  }
  // One step `dt_ms` after the last, wanting `torque_nm` (mode set) or nothing.
  void step(bool want, bool acknowledged, std::int64_t dt_ms = 1, double torque_nm = 50.0,
            bool allowed = true) {
    now_ns_ += dt_ms * kMs;
    EngineRequest<Scalar> wanted{};
    if (want) wanted = {InterventionMode::set, from_double<Scalar>(torque_nm), true};
    handshake_.update(wanted, acknowledged, allowed, now_ns_);
  }
  [[nodiscard]] HandshakeState state() const { return handshake_.state(); }
  [[nodiscard]] bool requesting() const {
    return handshake_.request().mode != InterventionMode::none;
  }

  Calibration<Scalar> calibration_{};
  EngineHandshake<Scalar> handshake_{};
  std::int64_t now_ns_ = 5'000 * kMs;
};
using Scalars = ::testing::Types<double, float, Q40_24>;
TYPED_TEST_SUITE(EngineHandshakeTest, Scalars);

TYPED_TEST(EngineHandshakeTest, IdleWithoutRequest) {
  this->step(false, false);
  EXPECT_EQ(this->state(), HandshakeState::idle);
  EXPECT_FALSE(this->requesting());
  EXPECT_TRUE(this->handshake_.available());
}

TYPED_TEST(EngineHandshakeTest, RequestedThenActiveOnAcknowledgement) {
  this->step(true, false);
  EXPECT_EQ(this->state(), HandshakeState::requested);
  EXPECT_TRUE(this->requesting());
  EXPECT_TRUE(this->handshake_.request().fast_path);
  this->step(true, true);
  EXPECT_EQ(this->state(), HandshakeState::active);
  EXPECT_TRUE(this->requesting());
}

TYPED_TEST(EngineHandshakeTest, RequestEndsIntoIdle) {
  this->step(true, true);
  ASSERT_EQ(this->state(), HandshakeState::active);
  this->step(false, true);
  EXPECT_EQ(this->state(), HandshakeState::idle);
  EXPECT_FALSE(this->requesting());
}

TYPED_TEST(EngineHandshakeTest, NotAllowedDropsTheRequest) {
  this->step(true, true);
  this->step(true, true, 1, 50.0, /*allowed=*/false);
  EXPECT_EQ(this->state(), HandshakeState::idle);
  EXPECT_FALSE(this->requesting());
}

TYPED_TEST(EngineHandshakeTest, TorqueIsClampedToTheCalibratedRange) {
  this->step(true, true, 1, 500.0);
  EXPECT_EQ(to_double(this->handshake_.request().torque_nm), 180.0);
  this->step(true, true, 1, -500.0);
  EXPECT_EQ(to_double(this->handshake_.request().torque_nm), -40.0);
  this->step(true, true, 1, 12.5);
  EXPECT_EQ(to_double(this->handshake_.request().torque_nm), 12.5);
}

// Never acknowledged: the request stands for ack_timeout_s from its first step, then the ECU
// counts as unavailable (clutch-only shifting) until rearmed.
TYPED_TEST(EngineHandshakeTest, UnacknowledgedRequestTimesOutAfterAckTimeout) {
  this->step(true, false);  // t = 0: the request begins
  for (int ms = 1; ms <= 60; ++ms) {
    this->step(true, false);
    ASSERT_EQ(this->state(), HandshakeState::requested) << ms << " ms";
  }
  this->step(true, false);  // 61 ms
  EXPECT_EQ(this->state(), HandshakeState::unavailable);
  EXPECT_FALSE(this->requesting());
  EXPECT_FALSE(this->handshake_.available());
  // Stays unavailable, even if the ECU now answers, until the next shift rearms it.
  this->step(true, true);
  EXPECT_EQ(this->state(), HandshakeState::unavailable);
  EXPECT_FALSE(this->requesting());
  this->step(false, false);
  EXPECT_EQ(this->state(), HandshakeState::unavailable);
  this->handshake_.rearm();
  EXPECT_EQ(this->state(), HandshakeState::idle);
  this->step(true, true);
  EXPECT_EQ(this->state(), HandshakeState::active);
}

// The deadline is time, not a count of steps: steps 20 ms apart reach it after 80 ms (the
// fourth step past the start), where a per-step sum of step_s would have waited 61 steps.
TYPED_TEST(EngineHandshakeTest, LateStepsDoNotStretchTheAcknowledgementDeadline) {
  this->step(true, false, 20);
  this->step(true, false, 20);
  this->step(true, false, 20);
  EXPECT_EQ(this->state(), HandshakeState::requested);  // 40 ms
  this->step(true, false, 20);                          // 60 ms: not beyond
  EXPECT_EQ(this->state(), HandshakeState::requested);
  this->step(true, false, 20);  // 80 ms
  EXPECT_EQ(this->state(), HandshakeState::unavailable);
}

// An ECU that withdraws its acknowledgement while the request stands (it ended the
// intervention on its own, or lost it) is given ack_timeout_s to come back, then the
// handshake gives up: it used to stay active for ever.
TYPED_TEST(EngineHandshakeTest, WithdrawnAcknowledgementEndsTheInterventionAfterAckTimeout) {
  this->step(true, true);  // active, last acknowledged here
  for (int ms = 1; ms <= 60; ++ms) {
    this->step(true, false);
    ASSERT_EQ(this->state(), HandshakeState::active) << ms << " ms";  // the ECU may lag
  }
  this->step(true, false);
  EXPECT_EQ(this->state(), HandshakeState::unavailable);
  EXPECT_FALSE(this->requesting());
}

TYPED_TEST(EngineHandshakeTest, BriefLagOfTheAcknowledgementKeepsItActive) {
  this->step(true, true);
  for (int ms = 1; ms <= 30; ++ms)
    this->step(true, false);
  this->step(true, true);  // back: the deadline starts again from here
  for (int ms = 1; ms <= 60; ++ms) {
    this->step(true, false);
    ASSERT_EQ(this->state(), HandshakeState::active) << ms << " ms";
  }
}

TYPED_TEST(EngineHandshakeTest, ResetReturnsToIdleWithoutRequest) {
  this->step(true, true);
  this->handshake_.reset();
  EXPECT_EQ(this->state(), HandshakeState::idle);
  EXPECT_FALSE(this->requesting());
}

}  // namespace
}  // namespace flyshift::firmware
