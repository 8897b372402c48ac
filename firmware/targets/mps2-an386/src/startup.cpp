// Startup of every mps2-an386 image: the vector table, the reset handler (FPU on, .data
// copied from flash, .bss zeroed, the stack painted for the high-water mark, static
// constructors, main) and the fault handlers. No C runtime start files are linked
// (-nostartfiles): this is all that runs before main.
#include <array>
#include <cstdint>

#include "flyshift/mps2/board.hpp"

// Linker script symbols (ld/sections.ld).
extern "C" {
extern std::uint32_t flyshift_data_start;
extern std::uint32_t flyshift_data_end;
extern const std::uint32_t flyshift_data_load;
extern std::uint32_t flyshift_bss_start;
extern std::uint32_t flyshift_bss_end;
extern std::uint32_t flyshift_stack_limit;
extern std::uint32_t flyshift_stack_top;
extern std::uint32_t flyshift_stack_paint_end;
using InitFunction = void (*)();
extern const InitFunction flyshift_init_array_start;
extern const InitFunction flyshift_init_array_end;
}

// The target main: each image defines it (firmware_main.cpp, pil_main.cpp).
[[noreturn]] void flyshift_main();

namespace flyshift::mps2 {

// What the unused stack holds, for stack_high_water_bytes().
inline constexpr std::uint32_t kStackPaint = 0x57AC57ACU;

[[nodiscard]] std::uint32_t stack_high_water_bytes();
std::uint32_t stack_high_water_bytes() {
  const std::uint32_t* word = &flyshift_stack_limit;
  while (word < &flyshift_stack_top && *word == kStackPaint)
    ++word;
  return static_cast<std::uint32_t>(&flyshift_stack_top - word) * 4U;
}

}  // namespace flyshift::mps2

// An image never exits, so the destructors of its static objects never run: registering
// them (what the compiler emits for a static object with a destructor, e.g. a class with a
// virtual destructor such as hal::CanBus) does nothing, and needs no table.
extern "C" {
// NOLINTNEXTLINE(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): the C++ ABI's names
void* __dso_handle = nullptr;
// NOLINTNEXTLINE(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp)
int __aeabi_atexit(void* object, void (*destroy)(void*), void* dso_handle);
// NOLINTNEXTLINE(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp)
int __aeabi_atexit(void* /*object*/, void (* /*destroy*/)(void*), void* /*dso_handle*/) {
  return 0;
}
}

namespace {

using Handler = void (*)();

// The word copies run before the FPU is on and before .data exists: plain loops, nothing
// that could call into code expecting either.
}  // namespace

extern "C" [[noreturn]] void Reset_Handler();
extern "C" void Reset_Handler() {
  // CP10 and CP11 (the FPU) full access, before the first floating-point instruction.
  volatile std::uint32_t& cpacr = flyshift::mps2::reg(flyshift::mps2::scs::kCpacr);
  cpacr = cpacr | (0xFU << 20U);
  asm volatile("dsb\n\tisb" ::: "memory");
  const std::uint32_t* from = &flyshift_data_load;
  for (std::uint32_t* to = &flyshift_data_start; to < &flyshift_data_end;)
    *to++ = *from++;
  for (std::uint32_t* word = &flyshift_bss_start; word < &flyshift_bss_end;)
    *word++ = 0U;
  // Paint the stack below the reset handler's own frame.
  for (std::uint32_t* word = &flyshift_stack_limit; word < &flyshift_stack_paint_end;) {
    *word++ = flyshift::mps2::kStackPaint;
  }
  for (const InitFunction* init = &flyshift_init_array_start; init < &flyshift_init_array_end;
       ++init) {
    (*init)();
  }
  flyshift_main();
}

namespace {

[[noreturn]] void nmi() {
  flyshift::mps2::on_fault("NMI");
}
[[noreturn]] void hard_fault() {
  flyshift::mps2::on_fault("HardFault");
}
[[noreturn]] void mem_manage() {
  flyshift::mps2::on_fault("MemManage fault");
}
[[noreturn]] void bus_fault() {
  flyshift::mps2::on_fault("BusFault");
}
[[noreturn]] void usage_fault() {
  flyshift::mps2::on_fault("UsageFault");
}
[[noreturn]] void unexpected() {
  flyshift::mps2::on_fault("unexpected exception or interrupt");
}

}  // namespace

// SysTick: each target main defines it (the firmware's 1-kHz tick, or nothing for PIL).
extern "C" void SysTick_Handler();
// UART0 receive (external interrupt 0): the firmware image's CAN port; unexpected elsewhere.
extern "C" [[gnu::weak]] void UART0RX_Handler();
extern "C" void UART0RX_Handler() {
  flyshift::mps2::on_fault("UART0 receive interrupt without a handler");
}

namespace {

// The AN386 image routes 32 external interrupts to the NVIC; none is used.
constexpr std::size_t kExternalInterrupts = 32;

struct VectorTable {
  const std::uint32_t* initial_stack_pointer;
  std::array<Handler, 15> system;
  std::array<Handler, kExternalInterrupts> external;
};

constexpr std::array<Handler, kExternalInterrupts> external_handlers() {
  std::array<Handler, kExternalInterrupts> handlers{};
  for (Handler& handler : handlers)
    handler = unexpected;
  handlers[0] = UART0RX_Handler;
  return handlers;
}

}  // namespace

// Placed at address 0 by the linker script (VTOR resets to 0).
extern "C" {
[[gnu::section(".vectors"), gnu::used]] const VectorTable flyshift_vector_table = {
    &flyshift_stack_top,
    {Reset_Handler, nmi, hard_fault, mem_manage, bus_fault, usage_fault, nullptr, nullptr, nullptr,
     nullptr, unexpected /* SVCall */, unexpected /* DebugMon */, nullptr, unexpected /* PendSV */,
     SysTick_Handler},
    external_handlers(),
};
}
