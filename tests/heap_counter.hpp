// A count of every heap allocation in the test process, for the no-allocation proofs of step()
// and solve().
#pragma once

namespace pathmpc_test {

/// Heap allocations made by this process so far: every call of malloc, calloc, realloc and the
/// aligned variants, and so every operator new (libstdc++'s calls malloc) and every Eigen
/// allocation (Eigen calls std::malloc, never operator new, so counting operator new alone misses
/// it). With glibc the allocation functions are replaced by counting ones that forward to glibc's
/// own (glibc's documented "Replacing malloc"); under AddressSanitizer, which owns them, the
/// sanitizer's malloc hook counts instead. The count covers code compiled in any file, including
/// the precompiled instances of the controller (Eigen's EIGEN_RUNTIME_NO_MALLOC check only sees
/// the files compiled with it).
long heap_allocations();

/// False where neither mechanism exists (heap_allocations() then stays 0 and proves nothing).
bool heap_counting_available();

}  // namespace pathmpc_test
