// The generated codecs for the signal shapes the vehicle contract does not use (Motorola,
// signed, 64-bit, IEEE float and double, simple multiplexing, an extended id, a 64-byte FD
// frame): tests/dbc/data/codec_shapes.dbc, generated at build time like can_dbc/, checked on
// random frames against the naive reference decoder and the library's physical conversion,
// and against the out-of-range policy of codec_support.hpp.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "flyshift/dbc/parser.hpp"
#include "flyshift/dbc/signal_codec.hpp"
#include "flyshift/test/codec_shapes.hpp"
#include "reference_decoder.hpp"

namespace flyshift::dbc {
namespace {

namespace shapes = flyshift::test_shapes;
using can::CodecStatus;

const Database& shapes_database() {
  static const ParseResult parsed = parse_dbc_file(FLYSHIFT_CODEC_SHAPES_DBC, ParseMode::strict);
  return parsed.database;
}

template <typename Value>
double as_double(Value value) {
  if constexpr (std::is_enum_v<Value>) {
    return static_cast<double>(static_cast<std::underlying_type_t<Value>>(value));
  } else {
    return static_cast<double>(value);
  }
}

// One signal of one decoded frame: the generated Raw and Physical members against the
// reference decoder (raw bits) and the library (physical value); a signal the multiplexor
// does not select keeps its start value.
class FrameCheck {
 public:
  FrameCheck(const Message& message, std::span<const std::uint8_t> payload)
      : message_(message), payload_(payload) {}

  template <typename RawValue, typename PhysicalValue>
  void signal(const char* name, RawValue raw, RawValue start_raw, PhysicalValue physical,
              PhysicalValue start_physical) {
    const Signal* signal = message_.find_signal(name);
    ASSERT_NE(signal, nullptr) << name;
    if (!signal_is_present(message_, *signal, payload_)) {
      EXPECT_EQ(raw, start_raw) << message_.name << "." << name << " (not selected)";
      EXPECT_EQ(as_double(physical), as_double(start_physical)) << message_.name << "." << name;
      return;
    }
    const std::uint64_t bits = reference::raw_bits(payload_, *signal);
    if constexpr (std::is_signed_v<RawValue>) {
      EXPECT_EQ(static_cast<std::int64_t>(raw), raw_bits_to_integer(*signal, bits))
          << message_.name << "." << name;
    } else {
      EXPECT_EQ(static_cast<std::uint64_t>(raw), bits) << message_.name << "." << name;
    }
    const double expected = raw_bits_to_physical(*signal, bits);
    const double got = as_double(physical);
    if (std::isnan(expected)) {
      EXPECT_TRUE(std::isnan(got)) << message_.name << "." << name;
    } else if (signal->bit_length == 1 && signal->value_descriptions.empty()) {
      EXPECT_EQ(got, expected) << message_.name << "." << name;
    } else {
      EXPECT_DOUBLE_EQ(got, expected) << message_.name << "." << name;
    }
  }

 private:
  const Message& message_;
  std::span<const std::uint8_t> payload_;
};

// Random payloads: the generated unpack agrees with the references signal by signal, and
// pack(unpack(payload)) keeps every present signal's bits and clears every other bit.
template <typename M, typename Members>
void check_random_frames(Members members, std::uint64_t seed) {
  const Message* message = shapes_database().find_message(std::string(M::kName));
  ASSERT_NE(message, nullptr) << M::kName;
  std::mt19937_64 random(seed);
  for (int trial = 0; trial < 3000; ++trial) {
    std::array<std::uint8_t, M::kLengthBytes> payload{};
    for (auto& byte : payload)
      byte = static_cast<std::uint8_t>(random());
    if (trial % 4 == 0) payload.fill(0xFFU);  // every sign bit and the top raw values
    typename M::Raw raw;
    ASSERT_TRUE(M::unpack(payload, raw).frame_done());
    typename M::template Physical<double> physical;
    ASSERT_TRUE(M::unpack(std::span<const std::uint8_t>(payload), physical).frame_done());
    FrameCheck check(*message, payload);
    members(check, raw, physical);
    if (::testing::Test::HasFailure()) return;

    std::array<std::uint8_t, M::kLengthBytes> repacked{};
    repacked.fill(0xA5U);
    ASSERT_TRUE(M::pack(raw, repacked).frame_done());
    for (std::uint32_t byte = 0; byte < M::kLengthBytes; ++byte) {
      for (std::uint32_t bit = 0; bit < 8; ++bit) {
        bool covered = false;
        for (const Signal& signal : message->signals) {
          if (signal_is_present(*message, signal, payload) &&
              reference::covers(signal, byte, bit)) {
            covered = true;
          }
        }
        const int expected = covered ? reference::payload_bit(payload, byte, bit) : 0;
        ASSERT_EQ(reference::payload_bit(repacked, byte, bit), expected)
            << M::kName << " byte " << byte << " bit " << bit;
      }
    }
  }
}

// Start values of a default-constructed Raw and Physical, for the members() lists below.
template <typename M>
struct Starts {
  typename M::Raw raw{};
  typename M::template Physical<double> physical{};
};

TEST(DbcGeneratedShapes, MotorolaSignedAndScaledAgreeWithTheReference) {
  using M = shapes::MotorolaMix;
  const Starts<M> s;
  check_random_frames<M>(
      [&](FrameCheck& c, const M::Raw& r, const M::Physical<double>& p) {
        c.signal("Unsigned12", r.Unsigned12, s.raw.Unsigned12, p.Unsigned12, s.physical.Unsigned12);
        c.signal("Signed10", r.Signed10, s.raw.Signed10, p.Signed10, s.physical.Signed10);
        c.signal("Flag", r.Flag, s.raw.Flag, p.Flag, s.physical.Flag);
        c.signal("Scaled9", r.Scaled9, s.raw.Scaled9, p.Scaled9, s.physical.Scaled9);
        c.signal("Signed32", r.Signed32, s.raw.Signed32, p.Signed32, s.physical.Signed32);
      },
      1);
}

TEST(DbcGeneratedShapes, SixtyFourBitSignalsAgreeWithTheReference) {
  using U = shapes::IntelUnsigned64;
  const Starts<U> su;
  check_random_frames<U>(
      [&](FrameCheck& c, const U::Raw& r, const U::Physical<double>& p) {
        c.signal("Unsigned64", r.Unsigned64, su.raw.Unsigned64, p.Unsigned64,
                 su.physical.Unsigned64);
      },
      2);
  using S = shapes::IntelSigned64;
  const Starts<S> ss;
  check_random_frames<S>(
      [&](FrameCheck& c, const S::Raw& r, const S::Physical<double>& p) {
        c.signal("Signed64", r.Signed64, ss.raw.Signed64, p.Signed64, ss.physical.Signed64);
      },
      3);
  using M = shapes::MotorolaScaled64;
  const Starts<M> sm;
  check_random_frames<M>(
      [&](FrameCheck& c, const M::Raw& r, const M::Physical<double>& p) {
        c.signal("Scaled64", r.Scaled64, sm.raw.Scaled64, p.Scaled64, sm.physical.Scaled64);
      },
      4);
}

TEST(DbcGeneratedShapes, IeeeSignalsAgreeWithTheReference) {
  using F = shapes::Floats;
  const Starts<F> sf;
  check_random_frames<F>(
      [&](FrameCheck& c, const F::Raw& r, const F::Physical<double>& p) {
        c.signal("Float32", r.Float32, sf.raw.Float32, p.Float32, sf.physical.Float32);
        c.signal("Float32Motorola", r.Float32Motorola, sf.raw.Float32Motorola, p.Float32Motorola,
                 sf.physical.Float32Motorola);
      },
      5);
  using D = shapes::Double;
  const Starts<D> sd;
  check_random_frames<D>(
      [&](FrameCheck& c, const D::Raw& r, const D::Physical<double>& p) {
        c.signal("Float64", r.Float64, sd.raw.Float64, p.Float64, sd.physical.Float64);
      },
      6);
}

TEST(DbcGeneratedShapes, MultiplexedSignalsFollowTheSelector) {
  using M = shapes::Multiplexed;
  const Starts<M> s;
  EXPECT_EQ(s.raw.PageD, 200U);  // GenSigStartValue
  check_random_frames<M>(
      [&](FrameCheck& c, const M::Raw& r, const M::Physical<double>& p) {
        c.signal("Selector", r.Selector, s.raw.Selector, p.Selector, s.physical.Selector);
        c.signal("Common", r.Common, s.raw.Common, p.Common, s.physical.Common);
        c.signal("PageA", r.PageA, s.raw.PageA, p.PageA, s.physical.PageA);
        c.signal("PageB", r.PageB, s.raw.PageB, p.PageB, s.physical.PageB);
        c.signal("PageC", r.PageC, s.raw.PageC, p.PageC, s.physical.PageC);
        c.signal("PageD", r.PageD, s.raw.PageD, p.PageD, s.physical.PageD);
      },
      7);
}

TEST(DbcGeneratedShapes, ExtendedIdAndFdFrames) {
  static_assert(shapes::Extended::kIsExtended && shapes::Extended::kFrameId == 352U);
  static_assert(!shapes::Extended::kIsFd);
  static_assert(shapes::Fd64::kIsFd && shapes::Fd64::kLengthBytes == 64U);
  using E = shapes::Extended;
  const Starts<E> se;
  check_random_frames<E>(
      [&](FrameCheck& c, const E::Raw& r, const E::Physical<double>& p) {
        c.signal("Wide24", r.Wide24, se.raw.Wide24, p.Wide24, se.physical.Wide24);
      },
      8);
  using F = shapes::Fd64;
  const Starts<F> sf;
  check_random_frames<F>(
      [&](FrameCheck& c, const F::Raw& r, const F::Physical<double>& p) {
        c.signal("Head", r.Head, sf.raw.Head, p.Head, sf.physical.Head);
        c.signal("Middle13", r.Middle13, sf.raw.Middle13, p.Middle13, sf.physical.Middle13);
        c.signal("TailMotorola", r.TailMotorola, sf.raw.TailMotorola, p.TailMotorola,
                 sf.physical.TailMotorola);
      },
      9);
}

// Physical -> bytes -> physical at the edges of the 64-bit raw ranges.
TEST(DbcGeneratedShapes, SixtyFourBitValuesRoundTripOverTheWholeRawRange) {
  for (const std::uint64_t value :
       {std::uint64_t{0}, std::uint64_t{1} << 63U, std::numeric_limits<std::uint64_t>::max()}) {
    shapes::IntelUnsigned64::Physical<double> sent;
    sent.Unsigned64 = value;
    std::array<std::uint8_t, 8> payload{};
    const auto packed = shapes::IntelUnsigned64::pack(sent, payload);
    EXPECT_TRUE(packed.ok()) << value;
    shapes::IntelUnsigned64::Physical<double> received;
    EXPECT_TRUE(shapes::IntelUnsigned64::unpack(payload, received).ok());
    EXPECT_EQ(received.Unsigned64, value);
  }
  for (const std::int64_t value : {std::numeric_limits<std::int64_t>::min(), std::int64_t{-1},
                                   std::numeric_limits<std::int64_t>::max()}) {
    shapes::IntelSigned64::Physical<double> sent;
    sent.Signed64 = value;
    std::array<std::uint8_t, 8> payload{};
    EXPECT_TRUE(shapes::IntelSigned64::pack(sent, payload).ok()) << value;
    shapes::IntelSigned64::Physical<double> received;
    EXPECT_TRUE(shapes::IntelSigned64::unpack(payload, received).ok());
    EXPECT_EQ(received.Signed64, value);
  }
  // Scaled, unsigned 64 bits: 0.5 * (2^64 - 2) decodes positive, and encodes back.
  std::array<std::uint8_t, 8> payload{};
  payload.fill(0xFFU);
  payload[7] = 0xFEU;
  shapes::MotorolaScaled64::Physical<double> received;
  EXPECT_TRUE(shapes::MotorolaScaled64::unpack(payload, received).ok());
  EXPECT_DOUBLE_EQ(received.Scaled64, 0.5 * 18446744073709551614.0);
  // Encoding stops at raw 2^63 - 1 (codec_support.hpp), saturated and said so.
  std::array<std::uint8_t, 8> repacked{};
  shapes::MotorolaScaled64::Physical<double> sent;
  sent.Scaled64 = received.Scaled64;
  const auto packed = shapes::MotorolaScaled64::pack(sent, repacked);
  EXPECT_EQ(packed.status, CodecStatus::saturated);
  EXPECT_EQ(repacked[0], 0x7FU);
  EXPECT_EQ(repacked[7], 0xFFU);
  sent.Scaled64 = 0.5 * 9223372036854775808.0;  // raw 2^63, which double cannot tell from
  EXPECT_TRUE(shapes::MotorolaScaled64::pack(sent, repacked).ok());  // 2^63 - 1
  EXPECT_EQ(repacked[0], 0x7FU);
  sent.Scaled64 = 1000.5;
  EXPECT_TRUE(shapes::MotorolaScaled64::pack(sent, repacked).ok());
  EXPECT_EQ(repacked[7], 0xD1U);  // raw 2001
  EXPECT_EQ(repacked[6], 0x07U);
}

// codec_support.hpp's policy holds for IEEE signals too: NaN and infinity send the start
// value and say not_finite; values beyond [min, max] (or beyond what a float holds) saturate
// and say so.
TEST(DbcGeneratedShapes, IeeeSignalsFollowTheOutOfRangePolicy) {
  using F = shapes::Floats;
  const F::Raw defaults{};
  EXPECT_EQ(defaults.Float32, std::bit_cast<std::uint32_t>(5.0F));  // GenSigStartValue 5
  EXPECT_DOUBLE_EQ(F::Physical<double>{}.Float32, 5.0);
  F::Physical<double> physical;
  F::Raw raw;
  physical.Float32 = std::numeric_limits<double>::quiet_NaN();
  physical.Float32Motorola = std::numeric_limits<double>::infinity();
  auto result = F::encode(physical, raw);
  EXPECT_EQ(result.status, CodecStatus::not_finite);
  EXPECT_EQ(result.signal_mask, 0b11U);
  EXPECT_EQ(raw.Float32, std::bit_cast<std::uint32_t>(5.0F));
  EXPECT_EQ(raw.Float32Motorola, std::bit_cast<std::uint32_t>(0.0F));

  physical.Float32 = 2000.0;           // [min, max] = [-1000, 1000]
  physical.Float32Motorola = 1.0e300;  // no range in the DBC; (x - 1) / 2 beyond FLT_MAX
  result = F::encode(physical, raw);
  EXPECT_EQ(result.status, CodecStatus::saturated);
  EXPECT_EQ(result.signal_mask, 0b11U);
  EXPECT_EQ(std::bit_cast<float>(raw.Float32), 1000.0F);
  EXPECT_EQ(std::bit_cast<float>(raw.Float32Motorola), std::numeric_limits<float>::max());

  physical.Float32 = -999.5;
  physical.Float32Motorola = 7.0;
  result = F::encode(physical, raw);
  EXPECT_TRUE(result.ok());
  EXPECT_EQ(std::bit_cast<float>(raw.Float32), -999.5F);
  EXPECT_EQ(std::bit_cast<float>(raw.Float32Motorola), 3.0F);

  // Decoding delivers what arrived and flags values beyond [min, max], NaN included.
  raw.Float32 = std::bit_cast<std::uint32_t>(2000.0F);
  raw.Float32Motorola = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN());
  F::Physical<double> received;
  result = F::decode(raw, received);
  EXPECT_EQ(result.status, CodecStatus::out_of_range);
  EXPECT_EQ(result.signal_mask, 0b01U);  // Float32Motorola has no range to be outside of
  EXPECT_DOUBLE_EQ(received.Float32, 2000.0);
  EXPECT_TRUE(std::isnan(received.Float32Motorola));
  raw.Float32 = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(F::decode(raw, received).status, CodecStatus::out_of_range);

  shapes::Double::Physical<double> wide;
  shapes::Double::Raw wide_raw;
  wide.Float64 = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(shapes::Double::encode(wide, wide_raw).status, CodecStatus::not_finite);
  EXPECT_EQ(wide_raw.Float64, std::bit_cast<std::uint64_t>(0.0));
  wide.Float64 = -2.0e6;
  EXPECT_EQ(shapes::Double::encode(wide, wide_raw).status, CodecStatus::saturated);
  EXPECT_EQ(std::bit_cast<double>(wide_raw.Float64), -1.0e6);
}

}  // namespace
}  // namespace flyshift::dbc
