#include "linux/record/allocation_count.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {

std::atomic<bool> g_armed{false};
std::atomic<std::size_t> g_count{0}, g_library{0}, g_other{0};
// Constant-initialised, in the executable: reading them allocates nothing (no lazy TLS set-up).
thread_local bool t_counting = false;  // this thread made the CountingScope
thread_local int t_library = 0;        // LibraryScopes open on this thread

void note() {
  if (!g_armed.load(std::memory_order_relaxed)) return;
  std::atomic<std::size_t>& counter = !t_counting ? g_other : t_library > 0 ? g_library : g_count;
  counter.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

#if !defined(__SANITIZE_ADDRESS__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  note();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
}
#endif

void* operator new(std::size_t n) {
  note();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t a) {
  note();
  const std::size_t align = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(align, (n + align - 1) / align * align)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace cfk::record {

std::size_t allocations_counted() { return g_count.load(); }
std::size_t allocations_in_libraries() { return g_library.load(); }
std::size_t allocations_on_other_threads() { return g_other.load(); }

CountingScope::CountingScope() {
  g_count.store(0);
  g_library.store(0);
  g_other.store(0);
  t_counting = true;
  g_armed.store(true);
}
CountingScope::~CountingScope() {
  g_armed.store(false);
  t_counting = false;
}

LibraryScope::LibraryScope() { ++t_library; }
LibraryScope::~LibraryScope() { --t_library; }

bool counts_malloc() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#else
  return true;
#endif
}

}  // namespace cfk::record
