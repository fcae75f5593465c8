// Counts heap calls (malloc, calloc, realloc, aligned allocations, operator new) made while armed.
// Link `svoc_malloc_guard` into a test executable: it interposes glibc's allocator entry points.
//
//   svoc::test::MallocGuard guard;   // arms on construction
//   ... code under test ...
//   EXPECT_EQ(guard.Count(), 0u);    // heap calls since construction (disarms on destruction)
#pragma once

#include <cstddef>

namespace svoc::test {

class MallocGuard {
 public:
  MallocGuard();
  ~MallocGuard();
  MallocGuard(const MallocGuard&) = delete;
  MallocGuard& operator=(const MallocGuard&) = delete;
  std::size_t Count() const;  // allocation calls while armed
};

// Per-thread mode: counts only the heap calls made by threads that armed themselves (e.g. the RT
// thread of an in-process HIL run, while LCM and telemetry threads allocate freely).
//   ThreadMallocGuard::Reset();  // from any thread, before
//   ThreadMallocGuard::ArmThisThread(); ... ThreadMallocGuard::DisarmThisThread();  // in the thread
//   EXPECT_EQ(ThreadMallocGuard::Count(), 0u);
struct ThreadMallocGuard {
  static void Reset();
  static void ArmThisThread();
  static void DisarmThisThread();
  static std::size_t Count();
};

}  // namespace svoc::test
