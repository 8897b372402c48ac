// The firmware's step allocates nothing: during a 60-s closed-loop run every call of
// Tcu::step runs with the global allocation functions trapped — operator new (replaced
// here) and malloc (through AddressSanitizer's allocation hooks in the sanitizer build, by
// wrapping glibc's malloc otherwise). Allocations outside the step (the simulator's own)
// are not counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "flyshift/sim/closed_loop.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define FLYSHIFT_ASAN 1
// Exported by the sanitizer runtime (compiler-rt's sanitizer/allocator_interface.h, which
// GCC 12 does not install): called for every allocation the sanitizer's allocator makes.
extern "C" int __sanitizer_install_malloc_and_free_hooks(  // NOLINT(readability-identifier-naming)
    void (*malloc_hook)(const volatile void*, std::size_t),
    void (*free_hook)(const volatile void*));
#endif

namespace {
std::atomic<bool> g_in_step{false};
std::atomic<long> g_allocations_in_step{0};

void count_allocation() {
  if (g_in_step.load(std::memory_order_relaxed)) g_allocations_in_step.fetch_add(1);
}
}  // namespace

// The replaced operator new takes its memory from malloc, so free() is its match; GCC
// cannot see that across the replacement and warns.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t size) {
  count_allocation();
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return ::operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

#if defined(FLYSHIFT_ASAN)
namespace {
void on_malloc(const volatile void* /*pointer*/, std::size_t /*size*/) {
  count_allocation();
}
void on_free(const volatile void* /*pointer*/) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t size);                 // NOLINT(readability-identifier-naming)
void* __libc_calloc(std::size_t n, std::size_t size);  // NOLINT(readability-identifier-naming)
void* __libc_realloc(void* p, std::size_t size);       // NOLINT(readability-identifier-naming)
void* malloc(std::size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
}
#endif

namespace flyshift::sim {
namespace {

TEST(ClosedLoopAllocation, TcuStepAllocatesNothingInSixtySeconds) {
  auto loaded = scenario::load_scenario(FLYSHIFT_SCENARIO_DIR "/closed_loop/upshift.toml");
  ASSERT_TRUE(loaded.ok());
  scenario::Scenario s = loaded.value();
  s.t_end_s = 60.0;
  s.stop_at_kmh.reset();
  auto configuration = scenario::build_configuration(s);
  ASSERT_TRUE(configuration.ok());
  auto calibration = build_calibration(s, configuration.value(), false);
  ASSERT_TRUE(calibration.ok());
  std::uint64_t steps = 0;
  ClosedLoopHooks hooks;
  hooks.around_tcu_step = [&](bool in_step) {
    g_in_step.store(in_step);
    if (!in_step) ++steps;
  };
#if defined(FLYSHIFT_ASAN)
  ASSERT_NE(g_hooks_installed, 0);  // the sanitizer took the hooks
#endif
  // The trap works: an allocation inside the window is seen.
  g_in_step.store(true);
  { const std::vector<int> probe(3); }
  g_in_step.store(false);
  ASSERT_GE(g_allocations_in_step.exchange(0), 1);  // new, and malloc beneath it where wrapped

  const ClosedLoopResult r = run_closed_loop(s, configuration.value(), calibration.value(), hooks);
  EXPECT_EQ(steps, 60000U);
  EXPECT_EQ(g_allocations_in_step.load(), 0);
  EXPECT_EQ(r.safety.violations, 0U);
  EXPECT_GE(r.summary.shifts.size(), 3U);  // the run did shift
}

}  // namespace
}  // namespace flyshift::sim
