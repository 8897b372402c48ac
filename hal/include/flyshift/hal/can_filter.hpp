// CanFilter: one receive filter, id/mask like SocketCAN's struct can_filter, with the frame
// format as a field instead of flag bits in the id. Firmware-clean.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/hal/can_frame.hpp"

namespace flyshift::hal {

// Filters a bus keeps at most. Fixed so that MemoryBus and target backends need no heap;
// hardware acceptance filters are scarcer than this anyway.
inline constexpr std::size_t kMaxCanFilters = 16;

enum class FrameFormat : std::uint8_t { kAny, kStandard, kExtended };

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t id_mask = 0;  // bits of the id that must equal `id`; 0 matches every id
  FrameFormat format = FrameFormat::kAny;
  bool inverted = false;  // match everything the id/mask/format test rejects

  // Exactly one identifier of one format.
  [[nodiscard]] static constexpr CanFilter exact(std::uint32_t frame_id, bool extended = false) {
    return {frame_id, extended ? kExtendedIdMask : kStandardIdMask,
            extended ? FrameFormat::kExtended : FrameFormat::kStandard, false};
  }

  // Whether a data or remote frame passes this filter. Error frames are not filtered.
  [[nodiscard]] constexpr bool matches(const CanFrame& frame) const {
    const bool format_ok =
        format == FrameFormat::kAny || (format == FrameFormat::kExtended) == frame.is_extended();
    const bool hit = format_ok && ((frame.id ^ id) & id_mask) == 0U;
    return hit != inverted;
  }
};

// Whether `frame` passes a filter list under the CanBus contract.
[[nodiscard]] constexpr bool passes_filters(std::span<const CanFilter> filters,
                                            const CanFrame& frame) {
  if (frame.is_error()) {
    return true;
  }
  return std::ranges::any_of(filters,
                             [&frame](const CanFilter& filter) { return filter.matches(frame); });
}

}  // namespace flyshift::hal
