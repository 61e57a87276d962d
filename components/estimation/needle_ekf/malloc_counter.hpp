#pragma once
// Test-only (linked into needle_ekf_test, not the library): counts C-heap allocation
// calls made anywhere in the process. See malloc_counter.cpp.
#include <cstdint>

namespace pliant::test {

/// Allocation calls (malloc/calloc/realloc/aligned_alloc/posix_memalign) so far.
std::uint64_t heap_allocation_calls();
/// False where the allocator cannot be replaced (non-glibc): callers should skip.
bool heap_counting_works();

}  // namespace pliant::test
