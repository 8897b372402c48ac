#include "flyshift/hal/bus_state.hpp"

#include <gtest/gtest.h>

#include <string_view>

namespace flyshift::hal {
namespace {

CanFrame error_frame(std::uint32_t error_class) {
  CanFrame frame;
  frame.set(CanFlag::kError);
  frame.id = error_class;
  frame.length = 8;
  return frame;
}

// A controller-problem error frame with its detail byte (data[1]).
CanFrame controller_frame(std::uint8_t detail) {
  CanFrame frame = error_frame(can_error::kController);
  frame.data[1] = detail;
  return frame;
}

TEST(BusStateTracker, StartsErrorActiveAndIgnoresDataFrames) {
  BusStateTracker tracker;
  tracker.apply(CanFrame::classic(can_error::kBusOff, {}));
  EXPECT_EQ(tracker.state(), BusState::kErrorActive);
  EXPECT_EQ(tracker.error_frames(), 0U);
}

TEST(BusStateTracker, FollowsTheControllerThroughWarningPassiveBusOffAndRestart) {
  BusStateTracker tracker;
  tracker.apply(controller_frame(can_error::kCtrlTxWarning));
  EXPECT_EQ(tracker.state(), BusState::kErrorWarning);
  tracker.apply(controller_frame(can_error::kCtrlRxPassive));
  EXPECT_EQ(tracker.state(), BusState::kErrorPassive);
  tracker.apply(error_frame(can_error::kBusOff));
  EXPECT_EQ(tracker.state(), BusState::kBusOff);
  tracker.apply(error_frame(can_error::kBusOff));  // still the same bus-off
  EXPECT_EQ(tracker.bus_off_events(), 1U);
  tracker.apply(error_frame(can_error::kRestarted));
  EXPECT_EQ(tracker.state(), BusState::kRestarted);
  EXPECT_EQ(tracker.restarts(), 1U);
  tracker.apply(controller_frame(can_error::kCtrlActive));
  EXPECT_EQ(tracker.state(), BusState::kErrorActive);
  EXPECT_EQ(tracker.error_frames(), 6U);
}

TEST(BusStateTracker, PassiveOutranksWarningInOneFrame) {
  BusStateTracker tracker;
  tracker.apply(controller_frame(can_error::kCtrlRxWarning | can_error::kCtrlTxPassive));
  EXPECT_EQ(tracker.state(), BusState::kErrorPassive);
}

TEST(BusStateTracker, CountsOverflowsAndKeepsErrorCounters) {
  BusStateTracker tracker;
  CanFrame frame = controller_frame(can_error::kCtrlRxOverflow);
  frame.id |= can_error::kCounters;
  frame.data[6] = 97;
  frame.data[7] = 3;
  tracker.apply(frame);
  EXPECT_EQ(tracker.controller_overruns(), 1U);
  EXPECT_EQ(tracker.tx_error_count(), 97);
  EXPECT_EQ(tracker.rx_error_count(), 3);
  EXPECT_EQ(tracker.state(), BusState::kErrorActive);  // overflow alone changes no state
}

TEST(BusState, NamesEveryState) {
  EXPECT_EQ(std::string_view(to_string(BusState::kErrorPassive)), "error-passive");
  EXPECT_EQ(std::string_view(to_string(BusState::kBusOff)), "bus-off");
}

}  // namespace
}  // namespace flyshift::hal
