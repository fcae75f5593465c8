// The RT machinery with a fake clock: overrun counting, histogram bins, the overrun policy,
// the SPSC queue, and that a refused SCHED_FIFO is reported as degraded (not silently ignored).
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>
#include <vector>

#include "rt_app/runtime/cyclic_runner.hpp"
#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/runtime/spsc_queue.hpp"

namespace svoc::rt {
namespace {

// Deadline arithmetic of the wall clock, without sleeping: SleepUntil() jumps the fake time to the
// deadline plus a scripted wake-up latency; the cycle function advances time by its "compute".
class FakeClock final : public PeriodicClock {
 public:
  explicit FakeClock(std::int64_t period_ns) : PeriodicClock(period_ns, nullptr) {}
  std::int64_t NowNs() const noexcept override { return now_; }
  void Advance(std::int64_t ns) { now_ += ns; }
  std::vector<std::int64_t> latencies;  // per cycle; 0 when exhausted

 protected:
  void SleepUntil(std::int64_t deadline_ns) noexcept override {
    const std::int64_t lat = n_ < latencies.size() ? latencies[n_] : 0;
    ++n_;
    if (now_ < deadline_ns + lat) now_ = deadline_ns + lat;  // a late cycle does not sleep
  }

 private:
  std::int64_t now_ = 1'000'000'000;
  std::size_t n_ = 0;
};

constexpr std::int64_t kP = 50'000;  // 50 us

TEST(LatencyHistogram, OneMicrosecondBinsWithOverflowAndPercentiles) {
  auto h = std::make_unique<LatencyHistogram>();
  h->Add(0);
  h->Add(999);      // bin 0
  h->Add(1000);     // bin 1
  h->Add(1999);     // bin 1
  h->Add(42'500);   // bin 42
  h->Add(-300);     // negative jitter -> bin 0
  h->Add(20'000'000);  // 20 ms -> overflow
  EXPECT_EQ(h->bin(0), 3u);
  EXPECT_EQ(h->bin(1), 2u);
  EXPECT_EQ(h->bin(42), 1u);
  EXPECT_EQ(h->overflow(), 1u);
  EXPECT_EQ(h->count(), 7u);
  EXPECT_EQ(h->min_ns(), -300);
  EXPECT_EQ(h->max_ns(), 20'000'000);
  EXPECT_EQ(h->PercentileNs(0.4), 1000);    // 3/7 are in bin 0 -> upper edge 1 us
  EXPECT_EQ(h->PercentileNs(0.7), 2000);    // 5/7 by bin 1
  EXPECT_EQ(h->PercentileNs(0.8), 43'000);  // bin 42
  EXPECT_EQ(h->PercentileNs(1.0), 20'000'000);  // overflow reports the max
}

TEST(CyclicRunner, OnTimeCyclesRecordWakeLatencyAndComputeWithoutOverruns) {
  FakeClock clk(kP);
  clk.latencies = {3'000, 7'500, 0};
  CyclicRunner r(clk, {});
  clk.Start();
  for (int i = 0; i < 3; ++i) {
    r.RunOnce([&](CycleContext& c) {
      EXPECT_EQ(c.scheduled_ns, clk.next_deadline_ns());
      clk.Advance(10'000);  // 10 us of compute
    });
  }
  EXPECT_EQ(r.stats().cycles.load(), 3u);
  EXPECT_EQ(r.stats().overruns.load(), 0u);
  EXPECT_EQ(r.latency().bin(3), 1u);
  EXPECT_EQ(r.latency().bin(7), 1u);
  EXPECT_EQ(r.latency().bin(0), 1u);
  EXPECT_EQ(r.compute().bin(10), 3u);
}

TEST(CyclicRunner, ACycleEndingAfterTheNextDeadlineIsAnOverrunAndMissedPeriodsAreSkipped) {
  FakeClock clk(kP);
  CyclicRunner r(clk, {});
  clk.Start();
  const std::int64_t d0 = clk.next_deadline_ns();
  // Cycle 0 computes 120 us: the deadlines at +50 and +100 us pass (2 missed), next is +150 us.
  r.RunOnce([&](CycleContext&) { clk.Advance(120'000); });
  EXPECT_EQ(r.stats().overruns.load(), 1u);
  EXPECT_EQ(r.stats().missed_deadlines.load(), 2u);
  EXPECT_EQ(clk.next_deadline_ns(), d0 + 3 * kP);
  // Exactly at the next deadline is on time.
  r.RunOnce([&](CycleContext&) { clk.Advance(kP); });
  EXPECT_EQ(r.stats().overruns.load(), 1u);
  EXPECT_EQ(r.stats().consecutive_overruns.load(), 0u);
  EXPECT_EQ(r.stats().max_consecutive_overruns.load(), 1u);
}

TEST(CyclicRunner, TripsToALatchedSafeStateAfterNConsecutiveOverrunsUntilRearmed) {
  FakeClock clk(kP);
  RunnerOptions o;
  o.max_consecutive_overruns = 3;
  CyclicRunner r(clk, o);
  clk.Start();
  std::vector<bool> safe;
  auto slow = [&](CycleContext& c) {
    safe.push_back(c.safe_state);
    clk.Advance(60'000);
  };
  auto fast = [&](CycleContext& c) {
    safe.push_back(c.safe_state);
    clk.Advance(1'000);
  };
  r.RunOnce(slow);
  r.RunOnce(slow);
  r.RunOnce(fast);  // breaks the run: 2 in a row do not trip
  EXPECT_FALSE(r.stats().tripped.load());
  r.RunOnce(slow);
  r.RunOnce(slow);
  r.RunOnce(slow);  // third in a row: trips
  EXPECT_TRUE(r.stats().tripped.load());
  EXPECT_EQ(r.stats().trip_cycle.load(), 5u);
  r.RunOnce(fast);
  r.RunOnce(fast);  // latched: on-time cycles do not clear it
  EXPECT_TRUE(r.stats().tripped.load());
  EXPECT_EQ(safe, (std::vector<bool>{false, false, false, false, false, false, true, true}));
  r.Rearm();
  r.RunOnce(fast);
  EXPECT_FALSE(safe.back());
  EXPECT_EQ(r.stats().overruns.load(), 5u);
  EXPECT_EQ(r.stats().max_consecutive_overruns.load(), 3u);
}

TEST(CyclicRunner, LateWakeUpsCountInTheLatencyHistogramAndCanCauseOverruns) {
  FakeClock clk(kP);
  clk.latencies = {55'000};  // woke 55 us late: already past the next deadline after any compute
  CyclicRunner r(clk, {});
  clk.Start();
  r.RunOnce([&](CycleContext&) { clk.Advance(1'000); });
  EXPECT_EQ(r.latency().bin(55), 1u);
  EXPECT_EQ(r.stats().overruns.load(), 1u);
}

// Lock-step: a fake input (what a front end is to the clock) that has a measurement for the first N
// waits; Read() gives its receive stamp.
class FakeInput final : public ReadableSource {
 public:
  int ready = 0;
  bool Read(std::int64_t* rx_time_ns) noexcept {
    if (ready <= 0) return false;
    --ready;
    *rx_time_ns = MonotonicNs() - 4'000;
    return true;
  }
  bool WaitReadable(std::int64_t) noexcept override { return ready > 0; }
};

TEST(CyclicRunner, LockStepStepsOncePerMeasurementCountsStallsAndNeverOverruns) {
  FakeInput fe;
  fe.ready = 5;
  LockStepClock clk(fe, 1'000'000, nullptr);
  RunnerOptions o;
  o.max_consecutive_stalls = 3;
  CyclicRunner r(clk, o);
  int steps = 0;
  const RunExit e = r.Run([&](CycleContext& c) {
    std::int64_t rx_time_ns = 0;
    ASSERT_TRUE(fe.Read(&rx_time_ns));
    c.input_stamp_ns = rx_time_ns;
    ++steps;
  });
  EXPECT_EQ(e, RunExit::kStalled);
  EXPECT_EQ(steps, 5);
  EXPECT_EQ(r.stats().cycles.load(), 5u);
  EXPECT_EQ(r.stats().stalls.load(), 3u);
  EXPECT_EQ(r.stats().overruns.load(), 0u);
  EXPECT_EQ(r.latency().count(), 5u);  // wake - receive stamp
  EXPECT_GT(r.latency().max_ns(), 0);  // measured from the receive stamp
}

TEST(SpscQueue, DropsAndCountsWhenFullNeverBlocks) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.TryPush(i));
  EXPECT_FALSE(q.TryPush(99));
  EXPECT_FALSE(q.TryPush(100));
  EXPECT_EQ(q.dropped(), 2u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.TryPop(&v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.TryPop(&v));
}

TEST(SpscQueue, TwoThreadsPassEveryItemInOrderOrCountIt) {
  auto q = std::make_unique<SpscQueue<std::uint64_t, 1024>>();
  constexpr std::uint64_t kN = 2'000'000;
  std::uint64_t got = 0, last = 0;
  bool ordered = true;
  std::thread consumer([&] {
    std::uint64_t v;
    while (got + q->dropped() < kN) {
      if (q->TryPop(&v)) {
        if (got && v <= last) ordered = false;
        last = v;
        ++got;
      }
    }
  });
  for (std::uint64_t i = 1; i <= kN; ++i) q->TryPush(i);
  consumer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(got + q->dropped(), kN);
}

TEST(ProcessSetup, RefusedSchedFifoIsReportedAsDegradedNotIgnored) {
  // In a forked child with RLIMIT_RTPRIO = 0 and no CAP_SYS_NICE effect for an unprivileged policy
  // change... as root the capability would override the limit, so drop to an unprivileged uid too.
  int pipefd[2];
  ASSERT_EQ(pipe(pipefd), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(pipefd[0]);
    rlimit rl{0, 0};
    setrlimit(RLIMIT_RTPRIO, &rl);
    if (geteuid() == 0) {
      if (setgid(65534) != 0 || setuid(65534) != 0) _exit(3);  // nobody: no CAP_SYS_NICE
    }
    RtSetupOptions o;
    o.lock_memory = false;
    o.fifo_priority = 80;
    const RtSetupReport r = SetupThread(o, "test", false);
    std::uint32_t flags = r.degraded;
    const bool has_msg = !r.messages.empty() && r.messages[0].find("DEGRADED") != std::string::npos &&
                         r.messages[0].find("SCHED_FIFO") != std::string::npos;
    if (!has_msg) flags |= 0x80000000u;
    if (write(pipefd[1], &flags, sizeof(flags)) != sizeof(flags)) _exit(4);
    _exit(0);
  }
  close(pipefd[1]);
  std::uint32_t flags = 0;
  ASSERT_EQ(read(pipefd[0], &flags, sizeof(flags)), static_cast<ssize_t>(sizeof(flags)));
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(flags, static_cast<std::uint32_t>(kDegradedFifo)) << "flags " << DescribeDegraded(flags);
}

TEST(ProcessSetup, RefusedMlockallIsReportedAsDegraded) {
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    rlimit rl{0, 0};
    setrlimit(RLIMIT_MEMLOCK, &rl);
    if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
    RtSetupOptions o;
    o.lock_memory = true;
    const RtSetupReport r = SetupProcess(o, "test", false);
    _exit(r.degraded == kDegradedMlock ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(ProcessSetup, ParsesCpuLists) {
  std::vector<int> v;
  EXPECT_TRUE(ParseCpuList("0-2,5", &v));
  EXPECT_EQ(v, (std::vector<int>{0, 1, 2, 5}));
  EXPECT_FALSE(ParseCpuList("a", &v));
  EXPECT_FALSE(ParseCpuList("3-1", &v));
  EXPECT_TRUE(ParseCpuList("", &v));
  EXPECT_TRUE(v.empty());
  EXPECT_TRUE(ParseCpuList("0, 1", &v));
  EXPECT_EQ(v, (std::vector<int>{0, 1}));
  // Bounded and strict (these were accepted: a 2^31-entry list with a signed overflow, and "0-1").
  EXPECT_FALSE(ParseCpuList("0-2147483647", &v));
  EXPECT_FALSE(ParseCpuList("0-99999", &v));
  EXPECT_FALSE(ParseCpuList("1024", &v));
  EXPECT_TRUE(ParseCpuList("1023", &v));
  EXPECT_FALSE(ParseCpuList("0-1x", &v));
  EXPECT_FALSE(ParseCpuList("-1", &v));
  EXPECT_FALSE(ParseCpuList("1,,2", &v));
  EXPECT_EQ(DescribeDegraded(kDegradedFifo | kDegradedMlock), "mlock,fifo");
}

}  // namespace
}  // namespace svoc::rt
