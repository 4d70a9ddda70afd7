// Counts every heap allocation of a test binary that links this file (allocation_counter.hpp):
// glibc's malloc, calloc, realloc and the aligned allocators, hooked here and forwarded to glibc's
// own (__libc_*), so that an allocation inside a shared library (MuJoCo, Eigen through malloc,
// Fast DDS) counts as one in ulna; and every global operator new (which allocates through them).
// Under ASan or TSan the sanitizer owns malloc: only operator new is counted there
// (malloc_hooked() says which).
#include "support/allocation_counter.hpp"

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ULNA_HOOK_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define ULNA_HOOK_MALLOC 0
#endif
#endif
#ifndef ULNA_HOOK_MALLOC
#define ULNA_HOOK_MALLOC 1
#endif

namespace {
std::atomic<long> g_allocations{0};
thread_local long t_allocations = 0;  // static TLS in the executable: touching it allocates nothing
inline void count() noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
}
}  // namespace

namespace ulna::test {
long allocations() noexcept { return g_allocations.load(std::memory_order_relaxed); }
long thread_allocations() noexcept { return t_allocations; }
bool malloc_hooked() noexcept { return ULNA_HOOK_MALLOC != 0; }
}  // namespace ulna::test

#if ULNA_HOOK_MALLOC
extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t n);
void* __libc_memalign(std::size_t alignment, std::size_t n);
void __libc_free(void* p);

void* malloc(std::size_t n) noexcept {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) noexcept { __libc_free(p); }
void* aligned_alloc(std::size_t alignment, std::size_t n) noexcept {
  count();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) noexcept {
  count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) noexcept {
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  count();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
}  // extern "C"
#endif

// operator new allocates through malloc: counted there when malloc is hooked, here otherwise
void* operator new(std::size_t n) {
  if (!ULNA_HOOK_MALLOC) count();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (!ULNA_HOOK_MALLOC) count();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
