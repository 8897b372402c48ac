// The mps2-an386 board (Arm MPS2 with the AN386 Cortex-M4 FPGA image; what
// `qemu-system-arm -M mps2-an386` emulates): the core's system registers that the startup
// code and the target mains use, and the hooks they share.
#pragma once

#include <cstdint>

namespace flyshift::mps2 {

// SYSCLK of the AN386 image: the core and SysTick run at 25 MHz.
inline constexpr std::uint32_t kCoreClockHz = 25'000'000U;

// A memory-mapped 32-bit register of the System Control Space.
[[nodiscard]] inline volatile std::uint32_t& reg(std::uint32_t address) {
  // NOLINTNEXTLINE(performance-no-int-to-ptr): a device register has a fixed address
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

namespace scs {
inline constexpr std::uint32_t kSysTickCtrl = 0xE000E010U;   // SYST_CSR
inline constexpr std::uint32_t kSysTickLoad = 0xE000E014U;   // SYST_RVR
inline constexpr std::uint32_t kSysTickValue = 0xE000E018U;  // SYST_CVR
inline constexpr std::uint32_t kCpacr = 0xE000ED88U;         // coprocessor access (FPU)
inline constexpr std::uint32_t kDemcr = 0xE000EDFCU;         // debug exception and monitor
inline constexpr std::uint32_t kDwtCtrl = 0xE0001000U;
inline constexpr std::uint32_t kDwtCyccnt = 0xE0001004U;
}  // namespace scs

// Called by every fault and unexpected interrupt with the exception's name. The firmware
// image stops there (a board's watchdog resets it); the PIL image reports and exits.
[[noreturn]] void on_fault(const char* what);

}  // namespace flyshift::mps2
