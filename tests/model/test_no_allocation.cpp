// Plant::step allocates nothing: the global allocation functions are replaced to count.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "flyshift/model/plant.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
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

namespace flyshift::model {
namespace {

TEST(PlantAllocation, StepAllocatesNothing) {
  Plant plant(fat_configuration());
  plant.reset({30.0, 2, 0.6, 400.0});
  const long before = g_allocations.load();
  for (int k = 0; k < 50000; ++k) {
    PlantInputs in;
    in.tvo = 0.6;
    in.clutch_capacity_command_nm = k < 10000 ? 400.0 : (k < 20000 ? 0.0 : 400.0);
    in.gear_command = k < 12000 ? 2 : 3;
    in.intervention = {k % 3 == 0 ? InterventionMode::limit : InterventionMode::none, 80.0, true};
    plant.step(in);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(plant.output().truth.mechanical_gear, 3);  // the run did shift
}

}  // namespace
}  // namespace flyshift::model
