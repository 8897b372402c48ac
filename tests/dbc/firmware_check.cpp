// Compiled with flyshift::firmware_flags (no exceptions, no RTTI) and the project warnings:
// proves the generated codecs are firmware-clean for float and double physical values, for
// the contract and for the shapes of tests/dbc/data/codec_shapes.dbc.
#include <array>
#include <cstdint>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/can/flyshift_hil.hpp"
#include "flyshift/test/codec_shapes.hpp"

namespace {

template <typename Message, typename Scalar>
bool round_trip() {
  std::array<std::uint8_t, Message::kLengthBytes> payload{};
  const typename Message::template Physical<Scalar> sent{};
  typename Message::template Physical<Scalar> received{};
  const auto packed = Message::pack(sent, payload);
  const auto unpacked = Message::unpack(payload, received);
  return packed.frame_done() && unpacked.frame_done();
}

template <typename Scalar>
bool all_messages() {
  namespace can = flyshift::can;
  bool ok =
      round_trip<can::TCU_ClutchCommand, Scalar>() && round_trip<can::CLU_ClutchStatus, Scalar>() &&
      round_trip<can::ECU_EngineData, Scalar>() && round_trip<can::SPD_PrimarySpeed, Scalar>() &&
      round_trip<can::TCU_GearCommand, Scalar>() && round_trip<can::GEA_GearStatus, Scalar>() &&
      round_trip<can::TCU_EngineRequest, Scalar>() && round_trip<can::ECU_EngineStatus, Scalar>() &&
      round_trip<can::SPD_OutputSpeed, Scalar>() && round_trip<can::SPD_FlywheelSpeed, Scalar>() &&
      round_trip<can::DRV_DriverControls, Scalar>() && round_trip<can::TCU_Status, Scalar>() &&
      round_trip<can::TCU_Estimates1, Scalar>() && round_trip<can::TCU_Estimates2, Scalar>() &&
      round_trip<can::TCU_Faults, Scalar>() && round_trip<can::hil::HIL_Tick, Scalar>() &&
      round_trip<can::hil::HIL_TickAck, Scalar>() &&
      round_trip<can::hil::HIL_ScenarioControl, Scalar>() &&
      round_trip<can::hil::HIL_ScenarioStatus, Scalar>();
  // The shapes the contract does not use: Motorola, 64-bit, IEEE, multiplexing, FD.
  namespace shapes = flyshift::test_shapes;
  ok = ok && round_trip<shapes::MotorolaMix, Scalar>() &&
       round_trip<shapes::IntelUnsigned64, Scalar>() &&
       round_trip<shapes::IntelSigned64, Scalar>() &&
       round_trip<shapes::MotorolaScaled64, Scalar>() && round_trip<shapes::Floats, Scalar>() &&
       round_trip<shapes::Double, Scalar>() && round_trip<shapes::Multiplexed, Scalar>() &&
       round_trip<shapes::Extended, Scalar>() && round_trip<shapes::Fd64, Scalar>();
  std::array<std::uint8_t, can::ECU_EngineData::kLengthBytes> payload{};
  ok = ok && can::ECU_EngineData::e2e_protect(payload, 1U).ok() &&
       can::ECU_EngineData::e2e_crc_ok(payload);
  return ok;
}

}  // namespace

// Referenced so that nothing is optimised away before the compiler has checked it.
bool flyshift_can_firmware_check() {
  return all_messages<float>() && all_messages<double>();
}
