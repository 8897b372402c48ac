// The processor-in-the-loop files, written and read alike by the host (tests/pil) and by the
// PIL image on the target, so neither side's struct layout matters: every value is encoded
// little-endian, field by field. Firmware-clean: no allocation, no exceptions.
//
// Input vector (the host records it from a SIL run):
//   "FSPILIN1"                                 8 bytes
//   u32 value count, then each calibration value as u32 (Calibration<float>, in the order of
//     for_each_calibration_value: floats as their IEEE bits, the rest as integers)
//   per control step: a step record (below) with the frames the TCU received in that step
// Output (the TCU's frames, from the target or from the host's run of the same TCU):
//   "FSPILOU1", then per step: a step record with the frames the TCU sent
// Step record: i64 now_ns, u16 frame count, then each frame as i64 timestamp_ns, u32 id,
//   u8 flags, u8 length, `length` payload bytes (none for a remote frame).
// Cost (target only): "FSPILCO1", then per step the u32 count of instructions of Tcu::step.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>

#include "flyshift/firmware/calibration.hpp"
#include "flyshift/firmware/calibration_values.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::pil {

using Magic = std::array<std::uint8_t, 8>;
inline constexpr Magic kInputMagic = {'F', 'S', 'P', 'I', 'L', 'I', 'N', '1'};
inline constexpr Magic kOutputMagic = {'F', 'S', 'P', 'I', 'L', 'O', 'U', '1'};
inline constexpr Magic kCostMagic = {'F', 'S', 'P', 'I', 'L', 'C', 'O', '1'};

// More frames than any step of a SIL run receives (about 3) or sends (at most 7).
inline constexpr std::size_t kMaxFramesPerStep = 64;
// The largest step record: header plus kMaxFramesPerStep FD frames.
inline constexpr std::size_t kMaxStepRecordBytes =
    8 + 2 + kMaxFramesPerStep * (8 + 4 + 1 + 1 + hal::kFdMaxLength);
inline constexpr std::size_t kMaxCalibrationValues = 256;

// Appends little-endian values to a caller's buffer; `overflow()` once anything did not fit.
class ByteWriter {
 public:
  explicit ByteWriter(std::span<std::uint8_t> buffer) : buffer_(buffer) {}

  void u8(std::uint8_t value) {
    if (size_ >= buffer_.size()) {
      overflow_ = true;
      return;
    }
    buffer_[size_++] = value;
  }
  void u16(std::uint16_t value) { unsigned_le(value, 2); }
  void u32(std::uint32_t value) { unsigned_le(value, 4); }
  void i64(std::int64_t value) { unsigned_le(static_cast<std::uint64_t>(value), 8); }
  void bytes(std::span<const std::uint8_t> data) {
    for (const std::uint8_t byte : data)
      u8(byte);
  }
  void frame(const hal::CanFrame& frame) {
    i64(frame.timestamp_ns);
    u32(frame.id);
    u8(frame.flags);
    u8(frame.length);
    bytes(frame.payload());
  }
  void step(std::int64_t now_ns, std::span<const hal::CanFrame> frames) {
    i64(now_ns);
    u16(static_cast<std::uint16_t>(frames.size()));
    for (const hal::CanFrame& f : frames)
      frame(f);
  }

  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] bool overflow() const { return overflow_; }
  [[nodiscard]] std::span<const std::uint8_t> written() const { return buffer_.first(size_); }
  void clear() { size_ = 0; }

 private:
  void unsigned_le(std::uint64_t value, int count) {
    for (int k = 0; k < count; ++k)
      u8(static_cast<std::uint8_t>(value >> (8 * k)));
  }

  std::span<std::uint8_t> buffer_;
  std::size_t size_ = 0;
  bool overflow_ = false;
};

// Reads little-endian values from bytes; `ok()` is false once a read ran past the end or a
// value was out of range, and every later read gives zeros.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}

  [[nodiscard]] std::uint8_t u8() {
    if (position_ >= bytes_.size()) {
      ok_ = false;
      return 0;
    }
    return bytes_[position_++];
  }
  [[nodiscard]] std::uint16_t u16() { return static_cast<std::uint16_t>(unsigned_le(2)); }
  [[nodiscard]] std::uint32_t u32() { return static_cast<std::uint32_t>(unsigned_le(4)); }
  [[nodiscard]] std::int64_t i64() { return static_cast<std::int64_t>(unsigned_le(8)); }
  [[nodiscard]] bool magic(const Magic& expected) {
    bool same = true;
    for (const std::uint8_t byte : expected)
      same = (u8() == byte) && same;
    if (!same) ok_ = false;
    return ok_;
  }
  // A frame as ByteWriter::frame wrote it; a length beyond its kind is an error.
  [[nodiscard]] hal::CanFrame frame() {
    hal::CanFrame f{};
    f.timestamp_ns = i64();
    f.id = u32();
    f.flags = u8();
    f.length = u8();
    if (f.check() != hal::CanFrameError::kOk) {
      ok_ = false;
      return hal::CanFrame{};
    }
    for (std::uint8_t& byte : f.payload())
      byte = u8();
    return f;
  }
  // A step record into `frames`; returns the number of frames (0 when not ok()).
  [[nodiscard]] std::size_t step(std::int64_t& now_ns, std::span<hal::CanFrame> frames) {
    now_ns = i64();
    const std::size_t count = u16();
    if (count > frames.size()) ok_ = false;
    if (!ok_) return 0;
    for (std::size_t k = 0; k < count; ++k)
      frames[k] = frame();
    return ok_ ? count : 0;
  }

  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] std::size_t position() const { return position_; }
  [[nodiscard]] std::size_t remaining() const { return bytes_.size() - position_; }
  [[nodiscard]] bool at_end() const { return position_ == bytes_.size(); }

 private:
  std::uint64_t unsigned_le(int count) {
    std::uint64_t value = 0;
    for (int k = 0; k < count; ++k)
      value |= std::uint64_t{u8()} << (8 * k);
    return ok_ ? value : 0;
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t position_ = 0;
  bool ok_ = true;
};

// A calibration value as the u32 the input vector holds.
template <typename Value>
[[nodiscard]] constexpr std::uint32_t calibration_word(const Value& value) {
  if constexpr (std::is_same_v<Value, float>) {
    return std::bit_cast<std::uint32_t>(value);
  } else if constexpr (std::is_enum_v<Value>) {
    return static_cast<std::uint32_t>(value);
  } else {
    static_assert(std::is_integral_v<Value>, "Calibration<float> holds floats, enums, integers");
    return static_cast<std::uint32_t>(value);
  }
}
template <typename Value>
[[nodiscard]] constexpr Value calibration_value(std::uint32_t word) {
  if constexpr (std::is_same_v<Value, float>) {
    return std::bit_cast<float>(word);
  } else if constexpr (std::is_same_v<Value, bool>) {
    return word != 0U;
  } else if constexpr (std::is_enum_v<Value>) {
    return static_cast<Value>(word);
  } else {
    return static_cast<Value>(static_cast<std::int32_t>(word));
  }
}

[[nodiscard]] inline std::size_t calibration_value_count() {
  firmware::Calibration<float> calibration{};
  std::size_t count = 0;
  firmware::for_each_calibration_value([&count](const auto& /*value*/) { ++count; }, calibration);
  return count;
}

// The header of an input vector: magic and calibration.
inline void write_input_header(ByteWriter& out, const firmware::Calibration<float>& calibration) {
  out.bytes(kInputMagic);
  out.u32(static_cast<std::uint32_t>(calibration_value_count()));
  firmware::for_each_calibration_value(
      [&out](const auto& value) { out.u32(calibration_word(value)); }, calibration);
}

// Reads the header; false (calibration untouched in part) on a wrong magic or value count.
[[nodiscard]] inline bool read_input_header(ByteReader& in,
                                            firmware::Calibration<float>& calibration) {
  if (!in.magic(kInputMagic)) return false;
  if (in.u32() != calibration_value_count()) return false;
  firmware::for_each_calibration_value(
      [&in](auto& value) {
        value = calibration_value<std::remove_cvref_t<decltype(value)>>(in.u32());
      },
      calibration);
  return in.ok();
}

}  // namespace flyshift::pil
