#pragma once
// Counts every heap allocation of the process (malloc, calloc, realloc,
// aligned variants, and so operator new) while counting is on. Link
// alloc-counter.cpp into a test binary: it interposes glibc's allocator.
#include <cstddef>

namespace hqp::test {

void startCountingAllocations();
/// Stops counting and returns the number of allocations since the start.
std::size_t stopCountingAllocations();

}  // namespace hqp::test
