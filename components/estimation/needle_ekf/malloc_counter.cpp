// Test-only heap-call counter: replaces the C allocator entry points of the test binary
// (glibc's documented malloc replacement; operator new and Eigen's aligned_malloc both
// end up here) and forwards to glibc's own implementation. Lets a test assert that
// predict()/update() never touch the heap, which no compile-time check can pin once the
// code calls into another library.
#include "estimation/needle_ekf/malloc_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstdlib>

namespace {
std::atomic<std::uint64_t> g_calls{0};
}

#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);

void* malloc(std::size_t size) noexcept {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  g_calls.fetch_add(1, std::memory_order_relaxed);
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}  // extern "C"
#endif

namespace pliant::test {

std::uint64_t heap_allocation_calls() { return g_calls.load(std::memory_order_relaxed); }

bool heap_counting_works() {
  // Through a volatile pointer so the compiler cannot elide the malloc/free pair.
  void* (*volatile do_malloc)(std::size_t) = &std::malloc;
  const std::uint64_t before = heap_allocation_calls();
  void* p = do_malloc(64);
  std::free(p);
  return heap_allocation_calls() > before;
}

}  // namespace pliant::test
