// tests/support/counting_allocator.cpp: see tests/counting_allocator.hpp. Written by hand: replacing the global
// allocation functions is what the standard offers for counting them, and no Debian library does it for a test.
#include "counting_allocator.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define PRESCIENT_COUNT_MALLOC 1
#else
#define PRESCIENT_COUNT_MALLOC 0
#endif

namespace {

std::atomic<long> g_new_calls{0};
std::atomic<long> g_malloc_calls{0};
std::atomic<bool> g_trap{false};
const void* volatile g_sink = nullptr;

inline void count(std::atomic<long>& counter) {
  counter.fetch_add(1, std::memory_order_relaxed);
  if (g_trap.load(std::memory_order_relaxed)) __builtin_trap();
}

void* counted_new(std::size_t size) {
  count(g_new_calls);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* counted_new_nothrow(std::size_t size) noexcept {
  count(g_new_calls);
  return std::malloc(size == 0 ? 1 : size);
}
void* counted_new_aligned(std::size_t size, std::align_val_t align) {
  count(g_new_calls);
  const auto a = static_cast<std::size_t>(align);
  const std::size_t rounded = (size + a - 1) / a * a;  // aligned_alloc wants a multiple of the alignment
  if (void* p = std::aligned_alloc(a, rounded == 0 ? a : rounded)) return p;
  throw std::bad_alloc();
}
void* counted_new_aligned_nothrow(std::size_t size, std::align_val_t align) noexcept {
  try {
    return counted_new_aligned(size, align);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}

}  // namespace

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return counted_new_nothrow(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return counted_new_nothrow(size); }
void* operator new(std::size_t size, std::align_val_t align) { return counted_new_aligned(size, align); }
void* operator new[](std::size_t size, std::align_val_t align) { return counted_new_aligned(size, align); }
void* operator new(std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
  return counted_new_aligned_nothrow(size, align);
}
void* operator new[](std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
  return counted_new_aligned_nothrow(size, align);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }

#if PRESCIENT_COUNT_MALLOC
// glibc's allocator under its internal names: these count and forward, replacing malloc process-wide (free stays
// glibc's own)
extern "C" {
void* __libc_malloc(std::size_t size) noexcept;
void* __libc_calloc(std::size_t n, std::size_t size) noexcept;
void* __libc_realloc(void* p, std::size_t size) noexcept;
void* __libc_memalign(std::size_t align, std::size_t size) noexcept;

void* malloc(std::size_t size) noexcept {
  count(g_malloc_calls);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count(g_malloc_calls);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  count(g_malloc_calls);
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t align, std::size_t size) noexcept {
  count(g_malloc_calls);
  return __libc_memalign(align, size);
}
void* memalign(std::size_t align, std::size_t size) noexcept {
  count(g_malloc_calls);
  return __libc_memalign(align, size);
}
int posix_memalign(void** out, std::size_t align, std::size_t size) noexcept {
  count(g_malloc_calls);
  if (align < sizeof(void*) || (align & (align - 1)) != 0) return 22;  // EINVAL
  void* p = __libc_memalign(align, size);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}  // extern "C"
#endif

namespace prescient::tests {

long new_calls() { return g_new_calls.load(); }
long malloc_calls() { return g_malloc_calls.load(); }
bool counts_malloc() { return PRESCIENT_COUNT_MALLOC != 0; }
void sink(const void* p) { g_sink = p; }

AllocationCount::AllocationCount() {
  const bool trap = std::getenv("PRESCIENT_TRAP_ALLOCATION") != nullptr;  // read before counting starts
  new0_ = new_calls();
  malloc0_ = malloc_calls();
  g_trap.store(trap);
}
AllocationCount::~AllocationCount() { g_trap.store(false); }
void AllocationCount::stop() { g_trap.store(false); }

}  // namespace prescient::tests
