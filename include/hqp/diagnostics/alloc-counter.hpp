#pragma once
// Counts every heap allocation of the process (malloc, calloc, realloc,
// aligned variants, and so operator new) while counting is on. The library
// hqp::alloc_counter interposes glibc's allocator for the whole process:
// link it only into executables that measure (the tests, the hqp tool),
// never into a library, and not with sanitizers (they own malloc).
#include <cstddef>

namespace hqp::diagnostics {

void startCountingAllocations();
/// Stops counting and returns the number of allocations since the start.
std::size_t stopCountingAllocations();

}  // namespace hqp::diagnostics
