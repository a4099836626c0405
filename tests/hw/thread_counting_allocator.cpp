// Global allocation functions that count the allocations of the calling thread only, for
// gcs_no_allocation_test.cpp: the emulator's own thread allocates freely (it is the
// controller, not the control program) and must not be counted. In their own translation
// unit so that the compiler cannot inline them into the test's code.
#include <cstdlib>
#include <new>

namespace {
thread_local long t_allocations = 0;
}  // namespace

long thread_allocation_count() { return t_allocations; }

void* operator new(std::size_t n) {
  ++t_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
