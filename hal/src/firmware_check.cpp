// Compiles every firmware-facing hal header under the firmware flags (-fno-exceptions
// -fno-rtti -fno-threadsafe-statics, warnings as errors) and instantiates what templates
// they have, so that a header slipping in an allocation, a throw or an OS header fails the
// build here instead of on the target. Nothing links this object.
#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_bus.hpp"
#include "flyshift/hal/can_filter.hpp"
#include "flyshift/hal/can_frame.hpp"
#include "flyshift/hal/clock.hpp"
#include "flyshift/hal/memory_bus.hpp"

namespace flyshift::hal {

// Referenced nowhere; exists to make the compiler emit the inline code.
bool firmware_check_memory_bus_round_trip();

bool firmware_check_memory_bus_round_trip() {
  SimulatedClock clock;
  MemoryBus bus(&clock);
  StaticMemoryBusNode<2> a(bus);
  StaticMemoryBusNode<2> b(bus);
  CanFrame frame = CanFrame::classic(0x123, {});
  if (a.send(frame) != SendStatus::kSent) {
    return false;
  }
  return b.receive(frame) == ReceiveStatus::kReceived;
}

}  // namespace flyshift::hal
