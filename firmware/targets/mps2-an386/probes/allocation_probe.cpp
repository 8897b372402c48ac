// Built only by the no-heap test (tests/pil): an image that allocates, which must not link.
// FLYSHIFT_PROBE_NEW allocates with operator new, FLYSHIFT_PROBE_MALLOC with malloc.
#include <cstdlib>

#include "flyshift/mps2/board.hpp"

namespace flyshift::mps2 {
void on_fault(const char* /*what*/) {
  for (;;) {
  }
}
}  // namespace flyshift::mps2

extern "C" void SysTick_Handler() {}

// The result is kept where the optimiser cannot drop the allocation.
volatile void* g_allocated = nullptr;  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)

void flyshift_main();
void flyshift_main() {
#if defined(FLYSHIFT_PROBE_NEW)
  g_allocated = new int(42);  // NOLINT(cppcoreguidelines-owning-memory)
#elif defined(FLYSHIFT_PROBE_MALLOC)
  g_allocated = std::malloc(16);  // NOLINT(cppcoreguidelines-no-malloc)
#endif
  for (;;) {
  }
}
