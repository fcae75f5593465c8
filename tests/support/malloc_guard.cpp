#include "tests/support/malloc_guard.hpp"

#include <atomic>
#include <cstdlib>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_armed{false};
std::atomic<std::size_t> g_count{0};
std::atomic<std::size_t> g_thread_count{0};
thread_local bool t_armed = false;  // initial-exec TLS of the executable: no allocation on access
inline void Note() {
  if (g_armed.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  if (t_armed) g_thread_count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  Note();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  Note();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  Note();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(std::size_t al, std::size_t n) {
  Note();
  return __libc_memalign(al, n);
}
void* aligned_alloc(std::size_t al, std::size_t n) {
  Note();
  return __libc_memalign(al, n);
}
int posix_memalign(void** out, std::size_t al, std::size_t n) {
  Note();
  *out = __libc_memalign(al, n);
  return *out ? 0 : 12;
}
}

namespace svoc::test {
MallocGuard::MallocGuard() {
  g_count.store(0);
  g_armed.store(true);
}
MallocGuard::~MallocGuard() { g_armed.store(false); }
std::size_t MallocGuard::Count() const { return g_count.load(); }
void ThreadMallocGuard::Reset() { g_thread_count.store(0); }
void ThreadMallocGuard::ArmThisThread() { t_armed = true; }
void ThreadMallocGuard::DisarmThisThread() { t_armed = false; }
std::size_t ThreadMallocGuard::Count() { return g_thread_count.load(); }
}  // namespace svoc::test
