// SysTick as a free-running down-counter of core clock ticks, for measuring code. On a real
// Cortex-M4F the core clock is the cycle clock, so the difference of two readings is cycles.
// Under QEMU it is virtual time: with -icount shift=N every instruction advances it by 2^N ns,
// so ticks * (1e9 / kCoreClockHz) / 2^N is the number of instructions (tests/bench/pil/
// bench_pil.cpp says why this and not the DWT cycle counter).
#pragma once

#include <cstdint>

#include "flyshift/mps2/board.hpp"

namespace flyshift::mps2::systick {

inline constexpr std::uint32_t kCounterMask = 0x00FFFFFFU;  // SysTick counts 24 bits

// Free-running from 2^24 - 1 on the processor clock, without interrupt.
inline void start_free_running() {
  reg(scs::kSysTickCtrl) = 0U;
  reg(scs::kSysTickLoad) = kCounterMask;
  reg(scs::kSysTickValue) = 0U;              // any write clears the counter
  reg(scs::kSysTickCtrl) = (1U << 2U) | 1U;  // CLKSOURCE = processor clock, ENABLE
}

[[nodiscard]] inline std::uint32_t now() {
  return reg(scs::kSysTickValue);
}

// Ticks from `earlier` to `later` (two readings of now(), less than 2^24 ticks apart).
[[nodiscard]] inline std::uint32_t elapsed(std::uint32_t earlier, std::uint32_t later) {
  return (earlier - later) & kCounterMask;  // it counts down
}

}  // namespace flyshift::mps2::systick
