// The cyclic runner: waits for the next cycle on a CycleClock, calls the cycle function, and measures
// every cycle: wake-up latency, compute time, overruns (cyclictest-style 1 us histograms). It holds
// no control math: the cycle function (the app's read -> Step -> write) is given to Run().
//
// Two clocks behind one interface (CycleClock):
//   * WallClock: absolute-deadline clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) at period_ns
//     (50 us). Wake-up latency = wake time - deadline.
//   * LockStepClock: one cycle per measurement received (simulated time, HIL): waits on the front
//     end's WaitReadable(). It has no deadlines (never overruns); wake-up latency = wake time -
//     the measurement's receive stamp, which the cycle function reports in CycleContext.
//
// OVERRUN POLICY (wall clock). A cycle overruns when it ends after the next cycle's deadline. Then:
//   1. it is counted (overruns: cycles that overran; missed_deadlines: deadlines that passed),
//   2. the missed periods are skipped: the next deadline is the first one still in the future (no
//      burst of catch-up cycles; the controller's sample counter comes from the measurement),
//   3. after `max_consecutive_overruns` overrunning cycles in a row the runner TRIPS: a latched safe
//      state (CycleContext::safe_state = true; the app then writes gates off and a zero reference
//      every cycle) until Rearm() - an explicit operator action, never automatic.
// Lock-step: a wait that times out is a stall (counted); after `max_consecutive_stalls` in a row
// (0 = never) Run() returns kStalled.
//
// Real-time safety: Run()/RunOnce() and the clocks' WaitNext/EndCycle/NowNs are noexcept and
// allocation-free (the clocks block only in clock_nanosleep / WaitReadable). stats() may be read
// from any thread (relaxed atomics, single writer).
#pragma once

#include "rt_app/runtime/monotonic.hpp"

#include <atomic>
#include <cstdint>
#include <ctime>

#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/readable_source.hpp"

namespace svoc::rt {

struct Wake {
  enum Kind : std::uint8_t { kCycle, kTimeout, kStop } kind = kStop;
  std::int64_t scheduled_ns = 0;  // deadline of this cycle; 0 = none (lock-step)
  std::int64_t wake_ns = 0;       // when the thread woke
};

class CycleClock {
 public:
  virtual ~CycleClock() = default;
  virtual void Start() noexcept = 0;                 // first deadline = now + period
  virtual Wake WaitNext() noexcept = 0;              // blocks until the next cycle is due
  virtual std::int64_t NowNs() const noexcept = 0;   // CLOCK_MONOTONIC (or fake) time
  // Called with the end time of a cycle; returns the number of deadlines missed (0 = on time).
  virtual std::uint32_t EndCycle(std::int64_t end_ns) noexcept = 0;
  virtual bool lock_step() const noexcept = 0;
};

// Periodic absolute-deadline clock; the sleeping and time source are virtual so a fake clock can
// test the deadline and overrun arithmetic without sleeping.
class PeriodicClock : public CycleClock {
 public:
  PeriodicClock(std::int64_t period_ns, const std::atomic<bool>* stop) noexcept
      : period_ns_(period_ns), stop_(stop) {}
  void Start() noexcept override { next_ns_ = NowNs() + period_ns_; }
  Wake WaitNext() noexcept override {
    if (stop_ && stop_->load(std::memory_order_relaxed)) return {Wake::kStop, 0, 0};
    SleepUntil(next_ns_);
    return {Wake::kCycle, next_ns_, NowNs()};
  }
  std::uint32_t EndCycle(std::int64_t end_ns) noexcept override {
    next_ns_ += period_ns_;
    if (end_ns <= next_ns_) return 0;
    const std::int64_t missed = (end_ns - next_ns_) / period_ns_ + 1;
    next_ns_ += missed * period_ns_;  // skip the missed periods
    return static_cast<std::uint32_t>(missed);
  }
  bool lock_step() const noexcept override { return false; }
  std::int64_t period_ns() const noexcept { return period_ns_; }
  std::int64_t next_deadline_ns() const noexcept { return next_ns_; }

 protected:
  virtual void SleepUntil(std::int64_t deadline_ns) noexcept = 0;

 private:
  std::int64_t period_ns_;
  const std::atomic<bool>* stop_;
  std::int64_t next_ns_ = 0;
};

class WallClock final : public PeriodicClock {
 public:
  using PeriodicClock::PeriodicClock;
  std::int64_t NowNs() const noexcept override { return MonotonicNs(); }

 protected:
  void SleepUntil(std::int64_t deadline_ns) noexcept override {
    timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000), static_cast<long>(deadline_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }
  }
};

class LockStepClock final : public CycleClock {
 public:
  static constexpr std::int64_t kStopSliceNs = 10'000'000;
  LockStepClock(ReadableSource& fe, std::int64_t timeout_ns, const std::atomic<bool>* stop) noexcept
      : fe_(&fe), timeout_ns_(timeout_ns), stop_(stop) {}
  void Start() noexcept override {}
  // Waits in slices of at most kStopSliceNs, so a stop request (a signal, the peer's announced end)
  // is seen within 10 ms, not after a whole timeout.
  Wake WaitNext() noexcept override {
    const std::int64_t deadline = MonotonicNs() + timeout_ns_;
    for (;;) {
      if (stop_ && stop_->load(std::memory_order_relaxed)) return {Wake::kStop, 0, 0};
      const std::int64_t left = deadline - MonotonicNs();
      if (left <= 0) return {Wake::kTimeout, 0, MonotonicNs()};
      if (fe_->WaitReadable(left < kStopSliceNs ? left : kStopSliceNs)) return {Wake::kCycle, 0, MonotonicNs()};
    }
  }
  std::int64_t NowNs() const noexcept override { return MonotonicNs(); }
  std::uint32_t EndCycle(std::int64_t) noexcept override { return 0; }
  bool lock_step() const noexcept override { return true; }

 private:
  ReadableSource* fe_;
  std::int64_t timeout_ns_;
  const std::atomic<bool>* stop_;
};

// What the cycle function sees and may set.
struct CycleContext {
  std::uint64_t cycle = 0;          // cycles run before this one
  std::int64_t wake_ns = 0;         // wake-up time
  std::int64_t scheduled_ns = 0;    // this cycle's deadline (wall clock); 0 in lock-step
  bool safe_state = false;          // the overrun policy tripped: write the safe state
  std::int64_t input_stamp_ns = 0;  // set by the function: receive time of the input it used
                                    // (lock-step latency reference); 0 = none
  bool stop = false;                // set by the function to end Run() after this cycle
};

struct RunnerOptions {
  int max_consecutive_overruns = 10;  // trip to the safe state after this many in a row (>= 1)
  int max_consecutive_stalls = 0;     // lock-step: give up after this many timeouts in a row (0 = never)
  std::uint64_t max_cycles = 0;       // stop after this many cycles (0 = no limit)
};

struct RunnerStats {  // single writer (the RT thread); readable from any thread
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> overruns{0};          // cycles that ended after the next deadline
  std::atomic<std::uint64_t> missed_deadlines{0};  // deadlines skipped because of overruns
  std::atomic<std::uint32_t> consecutive_overruns{0};
  std::atomic<std::uint32_t> max_consecutive_overruns{0};
  std::atomic<std::uint64_t> stalls{0};            // lock-step waits that timed out
  std::atomic<bool> tripped{false};                // latched safe state (overrun policy)
  std::atomic<std::uint64_t> trip_cycle{0};
  std::atomic<std::int64_t> last_latency_ns{0}, last_compute_ns{0};
};

enum class RunExit : std::uint8_t { kStopped, kMaxCycles, kStalled };

class CyclicRunner {
 public:
  CyclicRunner(CycleClock& clock, const RunnerOptions& opt) noexcept : clock_(&clock), opt_(opt) {
    if (opt_.max_consecutive_overruns < 1) opt_.max_consecutive_overruns = 1;
  }

  // One wait + (if a cycle is due) one cycle. Returns what the wait returned. A lock-step wait that
  // timed out calls timeout_fn(consecutive stalls so far) instead (the app's measurement watchdog).
  template <typename F>
  Wake::Kind RunOnce(F&& cycle_fn) noexcept {
    return RunOnce(cycle_fn, [](int) noexcept {});
  }
  template <typename F, typename T>
  Wake::Kind RunOnce(F&& cycle_fn, T&& timeout_fn) noexcept {
    const Wake w = clock_->WaitNext();
    if (w.kind == Wake::kTimeout) {
      Inc(stats_.stalls);
      ++consecutive_stalls_;
      timeout_fn(consecutive_stalls_);
      return w.kind;
    }
    if (w.kind != Wake::kCycle) return w.kind;
    consecutive_stalls_ = 0;
    CycleContext ctx;
    ctx.cycle = stats_.cycles.load(std::memory_order_relaxed);
    ctx.wake_ns = w.wake_ns;
    ctx.scheduled_ns = w.scheduled_ns;
    ctx.safe_state = stats_.tripped.load(std::memory_order_relaxed);
    const std::int64_t t0 = clock_->NowNs();
    cycle_fn(ctx);
    const std::int64_t t1 = clock_->NowNs();
    const std::int64_t ref = w.scheduled_ns != 0 ? w.scheduled_ns : ctx.input_stamp_ns;
    if (ref != 0) {
      const std::int64_t lat = w.wake_ns - ref;
      latency_.Add(lat);
      stats_.last_latency_ns.store(lat, std::memory_order_relaxed);
    }
    compute_.Add(t1 - t0);
    stats_.last_compute_ns.store(t1 - t0, std::memory_order_relaxed);
    const std::uint32_t missed = clock_->EndCycle(t1);
    if (missed > 0) {
      Inc(stats_.overruns);
      stats_.missed_deadlines.store(stats_.missed_deadlines.load(std::memory_order_relaxed) + missed,
                                    std::memory_order_relaxed);
      const std::uint32_t c = stats_.consecutive_overruns.load(std::memory_order_relaxed) + 1;
      stats_.consecutive_overruns.store(c, std::memory_order_relaxed);
      if (c > stats_.max_consecutive_overruns.load(std::memory_order_relaxed)) {
        stats_.max_consecutive_overruns.store(c, std::memory_order_relaxed);
      }
      if (static_cast<int>(c) >= opt_.max_consecutive_overruns && !stats_.tripped.load(std::memory_order_relaxed)) {
        stats_.trip_cycle.store(ctx.cycle, std::memory_order_relaxed);
        stats_.tripped.store(true, std::memory_order_release);
      }
    } else {
      stats_.consecutive_overruns.store(0, std::memory_order_relaxed);
    }
    Inc(stats_.cycles);
    stop_after_ = ctx.stop;
    return w.kind;
  }

  // Runs until the clock says stop, the cycle function sets ctx.stop, max_cycles, or too many stalls.
  template <typename F>
  RunExit Run(F&& cycle_fn) noexcept {
    return Run(cycle_fn, [](int) noexcept {});
  }
  template <typename F, typename T>
  RunExit Run(F&& cycle_fn, T&& timeout_fn) noexcept {
    clock_->Start();
    for (;;) {
      const Wake::Kind k = RunOnce(cycle_fn, timeout_fn);
      if (k == Wake::kStop || stop_after_) return RunExit::kStopped;
      if (opt_.max_cycles && stats_.cycles.load(std::memory_order_relaxed) >= opt_.max_cycles) return RunExit::kMaxCycles;
      if (k == Wake::kTimeout && opt_.max_consecutive_stalls && consecutive_stalls_ >= opt_.max_consecutive_stalls) {
        return RunExit::kStalled;
      }
    }
  }

  // Operator action: leave the latched safe state (not real-time relevant; call between cycles).
  void Rearm() noexcept {
    stats_.consecutive_overruns.store(0, std::memory_order_relaxed);
    stats_.tripped.store(false, std::memory_order_release);
  }
  const RunnerStats& stats() const noexcept { return stats_; }
  const LatencyHistogram& latency() const noexcept { return latency_; }
  const LatencyHistogram& compute() const noexcept { return compute_; }
  const RunnerOptions& options() const noexcept { return opt_; }

 private:
  template <typename A>
  static void Inc(A& a) noexcept {
    a.store(a.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  CycleClock* clock_;
  RunnerOptions opt_;
  RunnerStats stats_;
  LatencyHistogram latency_, compute_;
  int consecutive_stalls_ = 0;
  bool stop_after_ = false;
};

}  // namespace svoc::rt
