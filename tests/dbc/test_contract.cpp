// The vehicle contract (can_dbc/flyshift.dbc) against what issue 3 asks of it, item by item:
// nodes, the signals each direction carries, E2E protection and its comments, cycle times,
// ranges, units, value tables and start values; and the HIL traffic kept out of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

const Database& contract() {
  static const ParseResult parsed =
      parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + "/flyshift.dbc", ParseMode::strict);
  return parsed.database;
}

const Database& hil() {
  static const ParseResult parsed =
      parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + "/flyshift_hil.dbc", ParseMode::strict);
  return parsed.database;
}

bool has_label(const Signal& signal, std::string_view label) {
  return std::any_of(signal.value_descriptions.begin(), signal.value_descriptions.end(),
                     [&](const ValueDescription& v) { return v.label == label; });
}

// `message` goes from `sender` to `receiver` and carries `signals`, each received by
// `receiver`.
void expect_flow(const std::string& message_name, const std::string& sender,
                 const std::string& receiver, const std::vector<std::string>& signals) {
  const Message* message = contract().find_message(message_name);
  ASSERT_NE(message, nullptr) << message_name;
  EXPECT_EQ(message->transmitter, sender) << message_name;
  for (const std::string& name : signals) {
    const Signal* signal = message->find_signal(name);
    ASSERT_NE(signal, nullptr) << message_name << "." << name;
    EXPECT_NE(std::find(signal->receivers.begin(), signal->receivers.end(), receiver),
              signal->receivers.end())
        << message_name << "." << name << " is not received by " << receiver;
  }
}

const Signal& signal_of(const std::string& message_name, const std::string& signal_name) {
  const Message* message = contract().find_message(message_name);
  const Signal* signal = message == nullptr ? nullptr : message->find_signal(signal_name);
  if (signal == nullptr) {
    ADD_FAILURE() << message_name << "." << signal_name << " missing";
    static const Signal kNone;
    return kNone;
  }
  return *signal;
}

TEST(DbcContract, ParsesStrictlyWithTheIssuesNodes) {
  const ParseResult parsed =
      parse_dbc_file(std::string(FLYSHIFT_CAN_DBC_DIR) + "/flyshift.dbc", ParseMode::strict);
  ASSERT_TRUE(parsed.ok);
  std::set<std::string> nodes;
  for (const Node& node : contract().nodes)
    nodes.insert(node.name);
  EXPECT_EQ(nodes, (std::set<std::string>{"TCU", "ECU", "CLUTCH_ACT", "GEAR_ACT", "SPD_PRIMARY",
                                          "SPD_OUTPUT", "SPD_FLYWHEEL", "DRIVER_CTRL"}));
}

TEST(DbcContract, EngineAndTcuExchangeSpeedTorqueAndTheIntervention) {
  expect_flow("ECU_EngineData", "ECU", "TCU",
              {"EngineSpeed_rpm", "EngineTorqueActual_Nm", "EngineTorqueDriverDemand_Nm"});
  expect_flow("ECU_EngineStatus", "ECU", "TCU",
              {"AcceleratorPedal_pct", "TorqueInterventionActive", "EngineFaultState"});
  expect_flow("TCU_EngineRequest", "TCU", "ECU",
              {"TorqueInterventionMode", "TorqueInterventionRequest_Nm",
               "TorqueInterventionFastPath", "TcuReady", "ShiftInProgress"});
  const Signal& mode = signal_of("TCU_EngineRequest", "TorqueInterventionMode");
  for (const char* label : {"None", "Limit", "Set"})
    EXPECT_TRUE(has_label(mode, label)) << label;
  EXPECT_EQ(signal_of("TCU_EngineRequest", "TorqueInterventionRequest_Nm").unit, "Nm");
  EXPECT_EQ(signal_of("TCU_EngineRequest", "TcuReady").bit_length, 1U);
}

TEST(DbcContract, ActuatorsGetTargetsAndReportPositionGearAndFaults) {
  expect_flow("TCU_ClutchCommand", "TCU", "CLUTCH_ACT",
              {"ClutchCapacityTarget_Nm", "ClutchPositionTarget_pct"});
  expect_flow("TCU_GearCommand", "TCU", "GEAR_ACT", {"GearTarget", "GearActuatorRequest"});
  const Signal& request = signal_of("TCU_GearCommand", "GearActuatorRequest");
  EXPECT_TRUE(has_label(request, "Engage"));
  EXPECT_TRUE(has_label(request, "Disengage"));
  expect_flow(
      "CLU_ClutchStatus", "CLUTCH_ACT", "TCU",
      {"ClutchPosition_pct", "ClutchCapacityMeasured_Nm", "ClutchFaultActive", "ClutchFaultCode"});
  expect_flow(
      "GEA_GearStatus", "GEAR_ACT", "TCU",
      {"GearEngaged", "GearNeutral", "GearSynchronising", "GearFaultActive", "GearFaultCode"});
}

TEST(DbcContract, SpeedSensorsAndDriverControls) {
  expect_flow("SPD_PrimarySpeed", "SPD_PRIMARY", "TCU", {"PrimaryShaftSpeed_rpm"});
  expect_flow("SPD_OutputSpeed", "SPD_OUTPUT", "TCU", {"OutputShaftSpeed_rpm"});
  expect_flow("SPD_FlywheelSpeed", "SPD_FLYWHEEL", "TCU", {"FlywheelSpeed_rpm"});
  expect_flow("DRV_DriverControls", "DRIVER_CTRL", "TCU",
              {"SelectorPosition", "PaddleUp", "PaddleDown", "KickdownSwitch", "BrakePedalSwitch"});
  const Signal& selector = signal_of("DRV_DriverControls", "SelectorPosition");
  for (const char* label : {"Park", "Reverse", "Neutral", "Drive", "Manual"})
    EXPECT_TRUE(has_label(selector, label)) << label;
}

TEST(DbcContract, TcuReportsGearsPhaseStrategyEstimatesAndFaults) {
  expect_flow("TCU_Status", "TCU", "ECU",
              {"GearCurrent", "GearTarget", "ShiftPhase", "ShiftStrategy"});
  const Message* estimates1 = contract().find_message("TCU_Estimates1");
  const Message* estimates2 = contract().find_message("TCU_Estimates2");
  ASSERT_NE(estimates1, nullptr);
  ASSERT_NE(estimates2, nullptr);
  for (const char* name :
       {"FlywheelSpeedEstimate_rpm", "FlywheelEnergy_kJ", "RoadLoadTorque_Nm", "RoadGrade_pct"})
    EXPECT_NE(estimates1->find_signal(name), nullptr) << name;
  EXPECT_NE(estimates2->find_signal("ClutchTorqueEstimate_Nm"), nullptr);
  expect_flow("TCU_Faults", "TCU", "ECU", {"ActiveFaultCode", "ActiveFaultCount"});
}

// Every message but the informative observer estimates: AUTOSAR E2E profile 1 style, a
// unique data ID, a 4-bit alive counter and a byte-wide CRC, and a comment naming both.
TEST(DbcContract, SafetyRelevantMessagesAreE2eProtectedAndSaySo) {
  std::set<double> data_ids;
  std::size_t protected_messages = 0;
  for (const Message& message : contract().messages) {
    const auto profile = contract().message_attribute_text(message, "E2EProfile");
    const bool informative = message.name.starts_with("TCU_Estimates");
    if (informative) {
      EXPECT_EQ(profile.value_or("None"), "None") << message.name;
      continue;
    }
    ++protected_messages;
    EXPECT_EQ(profile.value_or("None"), "Profile1") << message.name;
    const auto data_id = contract().message_attribute_number(message, "E2EDataID");
    ASSERT_TRUE(data_id.has_value()) << message.name;
    EXPECT_GT(*data_id, 0.0) << message.name;
    EXPECT_TRUE(data_ids.insert(*data_id).second) << message.name << ": data ID used twice";
    std::array<char, 32> expected{};
    std::snprintf(expected.data(), expected.size(), "data ID 0x%04X",
                  static_cast<unsigned>(*data_id));
    EXPECT_NE(message.comment.find("E2E profile 1"), std::string::npos) << message.name;
    EXPECT_NE(message.comment.find(expected.data()), std::string::npos)
        << message.name << ": comment does not name " << expected.data();
    std::size_t counters = 0;
    std::size_t crcs = 0;
    for (const Signal& signal : message.signals) {
      const auto role = contract().signal_attribute_text(signal, "E2ESignalRole");
      if (role == "AliveCounter") {
        ++counters;
        EXPECT_EQ(signal.bit_length, 4U) << message.name;
      } else if (role == "CRC") {
        ++crcs;
        EXPECT_EQ(signal.bit_length, 8U) << message.name;
        EXPECT_EQ(signal.start_bit % 8, 0U) << message.name;
      }
    }
    EXPECT_EQ(counters, 1U) << message.name;
    EXPECT_EQ(crcs, 1U) << message.name;
  }
  EXPECT_EQ(protected_messages, 13U);
  EXPECT_NE(contract().comment.find("0x1D"), std::string::npos);  // SAE J1850 polynomial
}

// Cycle times, ranges, units, value tables and start values.
TEST(DbcContract, EverySignalHasRangeUnitValueTableAndStartValueAsNeeded) {
  for (const Message& message : contract().messages) {
    const auto cycle = contract().message_attribute_number(message, "GenMsgCycleTime");
    EXPECT_TRUE(cycle && *cycle > 0.0) << message.name << ": no GenMsgCycleTime";
    for (const Signal& signal : message.signals) {
      const std::string where = message.name + "." + signal.name;
      EXPECT_TRUE(signal.has_physical_range()) << where << ": no [min|max]";
      // A quantity named by its unit carries that unit.
      for (const auto& [suffix, unit] :
           std::array<std::pair<std::string_view, std::string_view>, 8>{{{"_rpm", "rpm"},
                                                                         {"_Nm", "Nm"},
                                                                         {"_pct", "%"},
                                                                         {"_kph", "km/h"},
                                                                         {"_kJ", "kJ"},
                                                                         {"_mm", "mm"},
                                                                         {"_bar", "bar"},
                                                                         {"_us", "us"}}}) {
        if (std::string_view(signal.name).ends_with(suffix)) {
          EXPECT_EQ(signal.unit, unit) << where;
        }
      }
      if (signal.factor != 1.0 && signal.unit.empty()) {
        EXPECT_EQ(signal.name, "SpeedRatioEstimate") << where << ": scaled but no unit";
      }
      const auto role = contract().signal_attribute_text(signal, "E2ESignalRole");
      const bool is_e2e = role && *role != "None";
      const bool enum_like = signal.factor == 1.0 && signal.offset == 0.0 &&
                             signal.bit_length >= 2 && signal.bit_length <= 16 &&
                             signal.unit.empty() && !is_e2e;
      if (enum_like) {
        EXPECT_FALSE(signal.value_descriptions.empty()) << where << ": no VAL_";
      }
      // Before the first frame arrives, a received enum reads "NotAvailable" where it has one.
      if (message.transmitter != "TCU" && has_label(signal, "NotAvailable")) {
        const auto start = contract().signal_attribute_number(signal, "GenSigStartValue");
        const auto not_available =
            std::find_if(signal.value_descriptions.begin(), signal.value_descriptions.end(),
                         [](const ValueDescription& v) { return v.label == "NotAvailable"; });
        ASSERT_TRUE(start.has_value()) << where;
        EXPECT_EQ(*start, static_cast<double>(not_available->value)) << where;
      }
    }
  }
}

TEST(DbcContract, SimulatorTrafficLivesInTheHilFileOnly) {
  for (const Message& message : contract().messages) {
    EXPECT_FALSE(message.name.starts_with("HIL_")) << message.name;
    EXPECT_EQ(hil().find_message(message.id, message.is_extended), nullptr)
        << message.name << ": the HIL file reuses its id";
  }
  ASSERT_NE(hil().find_message("HIL_Tick"), nullptr);
  ASSERT_NE(hil().find_message("HIL_ScenarioControl"), nullptr);
  for (const Node& node : contract().nodes)
    EXPECT_FALSE(node.name.starts_with("HIL_")) << node.name;
}

}  // namespace
}  // namespace flyshift::dbc
