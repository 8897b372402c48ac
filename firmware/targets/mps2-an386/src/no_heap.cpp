// The firmware has no heap (DESIGN.md §2), and the link proves it: whatever would allocate
// ends in a reference to a symbol that is defined nowhere, whose name says why, e.g.
//
//   undefined reference to `flyshift_error_the_firmware_has_no_heap_operator_new_is_used'
//
// - operator new (every form) is defined here to call such a symbol, so `new`, std::vector,
//   std::string, std::function with a large target... fail the link at their first use;
// - _sbrk, the one thing newlib's malloc, calloc, realloc and free grow the heap with, does
//   the same, so malloc fails the link even though newlib's libc.a is linked (for memcpy).
// With --gc-sections an unused function is dropped before the undefined reference counts:
// only an allocation that the image really contains fails.
//
// operator delete is defined to stop the core: virtual destructors (hal::CanBus, Clock)
// make the compiler emit "deleting destructors" that name it, although nothing is ever
// deleted, because nothing was allocated.
#include <cstddef>
#include <new>

#include "flyshift/mps2/board.hpp"

extern "C" {
// Defined nowhere, on purpose.
[[noreturn]] void flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
[[noreturn]] void flyshift_error_the_firmware_has_no_heap_malloc_is_used();

void* _sbrk(std::ptrdiff_t increment);
void* _sbrk(std::ptrdiff_t /*increment*/) {
  flyshift_error_the_firmware_has_no_heap_malloc_is_used();
}
}

// NOLINTBEGIN(misc-new-delete-overloads): each form only refers to the missing symbol
void* operator new(std::size_t /*size*/) {
  flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
}
void* operator new[](std::size_t /*size*/) {
  flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
}
void* operator new(std::size_t /*size*/, const std::nothrow_t& /*tag*/) noexcept {
  flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
}
void* operator new[](std::size_t /*size*/, const std::nothrow_t& /*tag*/) noexcept {
  flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
}
void* operator new(std::size_t /*size*/, std::align_val_t /*alignment*/) {
  flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
}
void* operator new[](std::size_t /*size*/, std::align_val_t /*alignment*/) {
  flyshift_error_the_firmware_has_no_heap_operator_new_is_used();
}

void operator delete(void* /*pointer*/) noexcept {
  flyshift::mps2::on_fault("operator delete called (nothing was allocated)");
}
void operator delete(void* /*pointer*/, std::size_t /*size*/) noexcept {
  flyshift::mps2::on_fault("operator delete called (nothing was allocated)");
}
void operator delete[](void* /*pointer*/) noexcept {
  flyshift::mps2::on_fault("operator delete called (nothing was allocated)");
}
void operator delete[](void* /*pointer*/, std::size_t /*size*/) noexcept {
  flyshift::mps2::on_fault("operator delete called (nothing was allocated)");
}
// NOLINTEND(misc-new-delete-overloads)

// A pure virtual function called through a half-built object: a programming error.
// NOLINTNEXTLINE(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp): the C++ ABI's name
extern "C" void __cxa_pure_virtual();
// NOLINTNEXTLINE(bugprone-reserved-identifier,cert-dcl37-c,cert-dcl51-cpp)
extern "C" void __cxa_pure_virtual() {
  flyshift::mps2::on_fault("pure virtual function called");
}
