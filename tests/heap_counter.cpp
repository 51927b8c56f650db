// The allocation counter of heap_counter.hpp. Compiled on its own (not in the unity build): it
// defines the C allocation functions, which no other file may see defined.
#include "heap_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstddef>

namespace {
std::atomic<long> g_heap_allocations{0};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// The sanitizer calls the hook on every allocation it serves (malloc, new, aligned variants).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void count_allocation(const volatile void*, std::size_t) { ++g_heap_allocations; }
void ignore_release(const volatile void*) {}
// Both hooks are required (the sanitizer ignores a null one); it returns 0 when it has no room.
const bool g_hooked =
    __sanitizer_install_malloc_and_free_hooks(count_allocation, ignore_release) != 0;
}  // namespace

namespace pathmpc_test {
long heap_allocations() { return g_heap_allocations.load(); }
bool heap_counting_available() { return g_hooked; }
}  // namespace pathmpc_test

#elif defined(__GLIBC__)
// glibc's allocator under its exported internal names; the replacements below forward to it, so
// memory from either side (e.g. strdup inside glibc) can be freed by the other.
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  // POSIX: a power of two and a multiple of sizeof(void*), else EINVAL (out untouched).
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  ++g_heap_allocations;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) noexcept {
  ++g_heap_allocations;
  return __libc_pvalloc(size);
}
void free(void* p) noexcept { __libc_free(p); }
}  // extern "C"

namespace pathmpc_test {
long heap_allocations() { return g_heap_allocations.load(); }
bool heap_counting_available() { return true; }
}  // namespace pathmpc_test

#else
namespace pathmpc_test {
long heap_allocations() { return g_heap_allocations.load(); }
bool heap_counting_available() { return false; }
}  // namespace pathmpc_test
#endif
