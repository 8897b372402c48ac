// libFuzzer target: every generated `unpack` (can_dbc/flyshift.dbc and flyshift_hil.dbc).
// The first byte picks the message, the rest is its payload, of any length. Properties:
// a span of the wrong length reads nothing (wrong_length); on the right length the raw
// values re-pack to a payload that unpacks and packs to itself; the physical values in
// double, float and the firmware's Q40_24 decode without undefined behaviour, and values in
// range in double re-encode to the same raw payload; the E2E check agrees with the CRC.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/can/flyshift.hpp"
#include "flyshift/can/flyshift_hil.hpp"
#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "fuzz_check.hpp"

namespace {

namespace can = flyshift::can;
using can::CodecStatus;

template <typename M>
void fuzz_message(std::span<const std::uint8_t> bytes) {
  typename M::Raw raw{};
  const can::CodecResult any_length = M::unpack(bytes, raw);
  FLYSHIFT_FUZZ_CHECK((any_length.status == CodecStatus::wrong_length) ==
                      (bytes.size() != M::kLengthBytes));

  std::array<std::uint8_t, M::kLengthBytes> payload{};
  std::copy_n(bytes.begin(), std::min(bytes.size(), payload.size()), payload.begin());
  FLYSHIFT_FUZZ_CHECK(M::unpack(payload, raw).frame_done());
  std::array<std::uint8_t, M::kLengthBytes> packed{};
  FLYSHIFT_FUZZ_CHECK(M::pack(raw, packed).frame_done());
  typename M::Raw raw_again{};
  FLYSHIFT_FUZZ_CHECK(M::unpack(packed, raw_again).frame_done());
  std::array<std::uint8_t, M::kLengthBytes> packed_again{};
  FLYSHIFT_FUZZ_CHECK(M::pack(raw_again, packed_again).frame_done());
  FLYSHIFT_FUZZ_CHECK(packed == packed_again);

  typename M::template Physical<double> physical{};
  const can::CodecResult decoded = M::unpack(payload, physical);
  FLYSHIFT_FUZZ_CHECK(decoded.frame_done());
  if (decoded.ok()) {
    std::array<std::uint8_t, M::kLengthBytes> encoded{};
    FLYSHIFT_FUZZ_CHECK(M::pack(physical, encoded).ok());
    FLYSHIFT_FUZZ_CHECK(encoded == packed);
  }
  typename M::template Physical<float> single{};
  FLYSHIFT_FUZZ_CHECK(M::unpack(payload, single).frame_done());
  typename M::template Physical<flyshift::firmware::Q40_24> fixed{};
  FLYSHIFT_FUZZ_CHECK(M::unpack(payload, fixed).frame_done());

  if constexpr (requires { M::kE2eDataId; }) {
    FLYSHIFT_FUZZ_CHECK(M::e2e_crc_ok(payload) == (payload[M::kE2eCrcByte] == M::e2e_crc(payload)));
    FLYSHIFT_FUZZ_CHECK(!M::e2e_crc_ok(bytes) || bytes.size() == M::kLengthBytes);
  }
}

// The messages of both contracts, one index each.
template <typename... M, typename... H>
void dispatch(can::MessageList<M...> /*contract*/, can::MessageList<H...> /*hil*/,
              std::size_t index, std::span<const std::uint8_t> bytes) {
  using Fuzz = void (*)(std::span<const std::uint8_t>);
  static constexpr std::array<Fuzz, sizeof...(M) + sizeof...(H)> kTargets = {&fuzz_message<M>...,
                                                                             &fuzz_message<H>...};
  kTargets[index % kTargets.size()](bytes);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  dispatch(can::MessageTypes{}, can::hil::MessageTypes{}, data[0],
           std::span<const std::uint8_t>(data + 1, size - 1));
  return 0;
}
