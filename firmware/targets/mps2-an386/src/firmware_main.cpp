// The firmware image: the TCU (Tcu<float>, the default calibration) stepped at 1 kHz from
// SysTick on the board's CAN port (slcan over UART0 here, README.md). Nothing of the test
// harness is linked: this is the image the flash and RAM budget is about.
#include <array>
#include <cstddef>
#include <cstdint>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/clock.hpp"
#include "flyshift/mps2/board.hpp"
#include "flyshift/mps2/slcan_uart_bus.hpp"

namespace {

constexpr std::uint32_t kStepHz = 1000U;
constexpr std::int64_t kNsPerStep = 1'000'000'000 / kStepHz;
// Frames taken from the bus per step: the contract sends the TCU about 1.2 a millisecond.
constexpr std::size_t kMaxReceivedPerStep = 16;

// Milliseconds since start, counted by the SysTick interrupt.
volatile std::uint32_t g_ticks = 0;  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)

// Monotonic time from the tick count: the HAL clock interface a port provides.
class SysTickClock final : public flyshift::hal::Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const override { return ns_of(ticks_64()); }
  [[nodiscard]] static std::int64_t ns_of(std::uint64_t ticks) {
    return static_cast<std::int64_t>(ticks) * kNsPerStep;
  }
  // The 32-bit tick count extended to 64 bits (it wraps after 49 days).
  [[nodiscard]] std::uint64_t ticks_64() const {
    const std::uint32_t now = g_ticks;
    if (now < last_) ++wraps_;
    last_ = now;
    return (std::uint64_t{wraps_} << 32U) | now;
  }

 private:
  mutable std::uint32_t last_ = 0;
  mutable std::uint32_t wraps_ = 0;
};

flyshift::firmware::Tcu<float> tcu;
flyshift::mps2::SlcanUartBus bus;
SysTickClock clock;
std::array<flyshift::hal::CanFrame, kMaxReceivedPerStep> received{};
std::array<flyshift::hal::CanFrame, flyshift::firmware::kMaxTxFramesPerStep> to_send{};

void start_tick() {
  using namespace flyshift::mps2;
  reg(scs::kSysTickLoad) = kCoreClockHz / kStepHz - 1U;
  reg(scs::kSysTickValue) = 0U;
  reg(scs::kSysTickCtrl) = (1U << 2U) | (1U << 1U) | 1U;  // processor clock, interrupt, on
}

}  // namespace

extern "C" void UART0RX_Handler() {
  bus.on_receive_interrupt();
}

extern "C" void SysTick_Handler() {
  g_ticks = g_ticks + 1U;
}

namespace flyshift::mps2 {
// A fault stops the TCU; the board's watchdog (not used under QEMU) resets it. The
// actuators fall back to their own safe state when the commands stop (DESIGN.md §3).
void on_fault(const char* /*what*/) {
  asm volatile("cpsid i" ::: "memory");
  for (;;) {
    asm volatile("wfi");
  }
}
}  // namespace flyshift::mps2

void flyshift_main();
void flyshift_main() {
  // An invalid calibration leaves the TCU in SafeState, still sending: nothing to do here.
  static_cast<void>(tcu.configure(flyshift::firmware::Calibration<float>{}));
  bus.start();
  start_tick();
  std::uint64_t stepped = clock.ticks_64();
  for (;;) {
    bus.poll();
    const std::uint64_t now = clock.ticks_64();
    if (now == stepped) {
      asm volatile("wfi");  // until the next tick or UART interrupt
      continue;
    }
    stepped = now;
    std::size_t count = 0;
    while (count < received.size() &&
           bus.receive(received[count]) == flyshift::hal::ReceiveStatus::kReceived) {
      if (!received[count].is_error()) ++count;
    }
    // The step's time is the tick it woke for, read once: a second reading could see the
    // next tick and give the step a time its frames were not judged at.
    const std::size_t written =
        tcu.step(SysTickClock::ns_of(now), std::span(received).first(count), to_send);
    for (std::size_t k = 0; k < written; ++k)
      static_cast<void>(bus.send(to_send[k]));
    bus.poll();
  }
}
