// CLOCK_MONOTONIC time and the poll-until-deadline loop the front ends and the board emulators share.
// Real-time safe: noexcept, allocation-free (blocks only inside `wait`, at most until the deadline).
#pragma once

#include <time.h>

#include <cstdint>

namespace svoc::rt {

inline std::int64_t MonotonicNs() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Repeats poll() until ready() or `timeout_ns` has passed, blocking in wait(ns_left) in between.
// Returns ready().
template <class Poll, class Ready, class Wait>
bool PollUntil(std::int64_t timeout_ns, Poll poll, Ready ready, Wait wait) noexcept {
  const std::int64_t deadline = MonotonicNs() + timeout_ns;
  for (;;) {
    poll();
    if (ready()) return true;
    const std::int64_t left = deadline - MonotonicNs();
    if (left <= 0) return false;
    wait(left);
  }
}

}  // namespace svoc::rt
