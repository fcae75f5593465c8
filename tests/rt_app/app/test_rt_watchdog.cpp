// svoc-rt's measurement watchdog and stream handling (stream_supervisor.hpp, control_cycle.hpp),
// in-process: the real RtNode and cyclic runner on their RT thread, the virtual plant in the loopback
// front end, and between them a scripted front end that makes the "plant" go silent, come back with
// its counter restarted, or jump its counter backwards. What must happen (docs/RELIABILITY.md):
//   * silent for lockstep_meas_timeout_ms (lock-step) / meas_timeout_periods periods (wall clock)
//     -> latched "measurement timeout" trip, every command from then on has the gates off;
//   * the sender comes back -> a new stream (sessions + 1), the trip stays latched (no automatic
//     restart: only an operator reset, tested over LCM in test_hil_faults.cpp);
//   * a counter that goes backwards without a silence (a sender that restarted faster than the
//     watchdog) -> latched "stale measurements" trip at once.
// The node runs on a fake clock (RtNodeOptions::clock): time moves only when the clock says so, so
// the limits are asserted exactly and nothing depends on the machine's load. One smoke test runs the
// real lock-step clock and asserts only what must hold on any machine (the order of events).
#include <gtest/gtest.h>

#include <time.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "plant_hil/loopback/loopback_frontend.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/app/rt_node.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/runtime/monotonic.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::test {
namespace {

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

// Forwards to the loopback plant; applies the script; records every command it is given.
class ScriptedFrontEnd final : public io::FrontEnd {
 public:
  explicit ScriptedFrontEnd(io::FrontEnd& inner, std::size_t max_cmds) : in_(inner) { cmds.reserve(max_cmds); }
  // Fake time: the clock's (measurements are stamped with it, silence never sleeps). Null: real time.
  const rt::CycleClock* clock = nullptr;
  // Script: at stream sample `kill_at` the sender goes silent for `dead_ns`, then resumes with its
  // counter restarted at 0 (`restart_counter`) or continuing. At stream sample `jump_at` the counter
  // jumps back by `jump_by` (no silence).
  std::uint64_t kill_at = kNever, jump_at = kNever, jump_by = 0;
  // At stream sample `repeat_at` the previous measurement is re-sent `repeats` times first (a stuck
  // counter / retransmissions), then the stream goes on.
  std::uint64_t repeat_at = kNever;
  int repeats = 0;
  std::int64_t dead_ns = 0;
  bool restart_counter = true;
  struct Cmd {
    std::uint64_t sample;
    bool gates;
    std::int64_t t_ns;
  };
  std::vector<Cmd> cmds;
  std::int64_t killed_ns = 0, revived_ns = 0;
  std::size_t killed_cmd = 0;  // commands written before the silence

  bool Open(std::string*) override { return true; }
  void Close() override {}
  bool Read(io::Measurement* m) noexcept override {
    if (Dead()) return false;
    if (repeats_left_ > 0) {
      --repeats_left_;
      return Emit(last_out_, m);
    }
    if (!held_) {
      if (!in_.Read(&held_m_)) return false;
      held_ = true;
      const std::uint64_t s = held_m_.sample - offset_;
      if (s == kill_at && killed_ns == 0) {
        killed_ns = Now();
        killed_cmd = cmds.size();
        dead_until_ = killed_ns + dead_ns;
        if (restart_counter) offset_ = held_m_.sample;  // the "new plant" starts at 0
        return false;
      }
      if (s == jump_at) offset_ += jump_by;
      if (s == repeat_at && repeats > 0) {
        repeats_left_ = repeats - 1;
        return Emit(last_out_, m);
      }
    }
    if (killed_ns && !revived_ns) revived_ns = Now();
    io::Measurement out = held_m_;
    out.sample = held_m_.sample - offset_;
    held_ = false;
    last_out_ = out;
    return Emit(out, m);
  }
  bool Write(const io::Command& c) noexcept override {
    if (cmds.size() < cmds.capacity()) cmds.push_back({c.sample, c.gates_enabled, Now()});
    io::Command raw = c;
    raw.sample = c.sample + offset_;
    return in_.Write(raw);
  }
  bool WaitReadable(std::int64_t timeout_ns) noexcept override {
    if (Dead()) {
      const std::int64_t left = std::min(timeout_ns, dead_until_ - Now());
      if (left > 0 && !clock) {
        const timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
        nanosleep(&ts, nullptr);
      }
      return false;
    }
    return held_ || repeats_left_ > 0 || in_.WaitReadable(timeout_ns);
  }
  const io::FrontEndStats& stats() const noexcept override { return in_.stats(); }
  const char* name() const noexcept override { return "scripted"; }

 private:
  std::int64_t Now() const noexcept { return clock ? clock->NowNs() : rt::MonotonicNs(); }
  bool Emit(const io::Measurement& out, io::Measurement* m) const noexcept {
    *m = out;
    if (clock) m->rx_time_ns = Now();
    return true;
  }
  bool Dead() const noexcept { return dead_until_ != 0 && Now() < dead_until_; }
  io::FrontEnd& in_;
  io::Measurement held_m_{}, last_out_{};
  int repeats_left_ = 0;
  bool held_ = false;
  std::uint64_t offset_ = 0;
  std::int64_t dead_until_ = 0;
};

// Lock-step on fake time: a cycle when the front end has a measurement (cycles take no time), else
// the wait times out after exactly timeout_ns.
class FakeLockStepClock final : public rt::CycleClock {
 public:
  FakeLockStepClock(io::FrontEnd& fe, std::int64_t timeout_ns) : fe_(&fe), timeout_ns_(timeout_ns) {}
  void Start() noexcept override {}
  rt::Wake WaitNext() noexcept override {
    if (fe_->WaitReadable(0)) return {rt::Wake::kCycle, 0, now_};
    now_ += timeout_ns_;
    return {rt::Wake::kTimeout, 0, now_};
  }
  std::int64_t NowNs() const noexcept override { return now_; }
  std::uint32_t EndCycle(std::int64_t) noexcept override { return 0; }
  bool lock_step() const noexcept override { return true; }

 private:
  io::FrontEnd* fe_;
  std::int64_t timeout_ns_;
  std::int64_t now_ = 1'000'000'000;
};

// The wall clock's deadline arithmetic on fake time: every wait ends exactly at its deadline.
class FakeWallClock final : public rt::PeriodicClock {
 public:
  explicit FakeWallClock(std::int64_t period_ns) : PeriodicClock(period_ns, nullptr) {}
  std::int64_t NowNs() const noexcept override { return now_; }

 protected:
  void SleepUntil(std::int64_t deadline_ns) noexcept override { now_ = std::max(now_, deadline_ns); }

 private:
  std::int64_t now_ = 1'000'000'000;
};

struct NodeSetup {
  app::RtNodeOptions o;
  plant::PlantConfig pc;
  sim::Scenario sc;
  NodeSetup() {
    const std::string root = SVOC_SOURCE_DIR;
    const std::string path = root + "/config/svoc.toml";
    const toml::table t = config::ParseFile(path);
    config::TableReader r(t, path);
    config::TableReader c = r.Table("controller");
    config::TableReader pt = r.Table("plant");
    config::TableReader rtt = r.Table("rt");
    o.cp = config::LoadControllerParams(c);
    pc = plant::LoadPlantConfig(pt);
    o.rt = app::LoadRtConfig(rtt);
    sc = sim::LoadScenario(root + "/scenarios/paper/fig09_power_step.toml");
    o.scenario = &sc;
    o.rt.lock_memory = false;
    o.rt.prefault_heap_kb = 0;
    o.rt.fifo_priority = 0;
    o.rt.lockstep_fifo_priority = 0;
    o.rt.cpus.clear();
    o.rt.io_cpus.clear();
    o.rt.max_consecutive_stalls = 0;  // never give up: the script decides
    o.quiet = true;
  }
};

// The first sample at which the gates were enabled, and whether they ever were after `from`.
std::uint64_t FirstGatesOn(const std::vector<ScriptedFrontEnd::Cmd>& c) {
  for (const auto& x : c)
    if (x.gates) return x.sample;
  return kNever;
}

// Counts the heap calls of the RT thread's loop (test_rt_alloc.cpp covers it with telemetry on).
void ArmMallocGuardOnTheRtThread(app::RtNodeOptions& o) {
  ThreadMallocGuard::Reset();
  o.on_rt_start = [] { ThreadMallocGuard::ArmThisThread(); };
  o.on_rt_end = [] { ThreadMallocGuard::DisarmThisThread(); };
}

// Every command from the silence on has the gates off; returns how many there were.
std::size_t ExpectGatesOffFrom(const ScriptedFrontEnd& fe) {
  EXPECT_GT(fe.killed_ns, 0) << "the script never went silent";
  for (std::size_t i = fe.killed_cmd; i < fe.cmds.size(); ++i) EXPECT_FALSE(fe.cmds[i].gates) << "sample " << fe.cmds[i].sample;
  return fe.cmds.size() - fe.killed_cmd;
}

// The node on a fake clock with the loopback plant behind the script. Lock-step: a wait times out
// after `ns`; wall clock: the period is `ns`.
struct FakeTimeBench {
  NodeSetup s;
  io::LoopbackFrontEnd lb{s.pc.params, s.o.cp.ts_s};
  ScriptedFrontEnd fe{lb, 20000};
  std::unique_ptr<rt::CycleClock> clock;
  std::uint64_t stalls = 0;  // the runner's (lock-step timeouts)
  FakeTimeBench(bool lockstep, std::int64_t ns, std::uint64_t steps) {
    s.o.stop_after_samples = steps;
    s.o.rt.clock = lockstep ? "lockstep" : "wallclock";
    if (lockstep) {
      clock = std::make_unique<FakeLockStepClock>(fe, ns);
    } else {
      s.o.rt.period_ns = ns;
      clock = std::make_unique<FakeWallClock>(ns);
    }
    fe.clock = clock.get();
    s.o.clock = clock.get();
  }
  app::RtSummary Run() {
    std::string err;
    app::RtNode node(s.o, fe);
    EXPECT_TRUE(node.Start(&err)) << err;
    EXPECT_EQ(node.Run(), 0);
    stalls = node.runner().stats().stalls.load();
    return node.summary();
  }
};

TEST(RtWatchdog, LockStepSilenceTripsAtExactlyTheTimeoutAndARestartedPlantStaysSafe) {
  FakeTimeBench b(true, 5'000'000, 12000);
  ScriptedFrontEnd& fe = b.fe;
  b.s.o.rt.lockstep_meas_timeout_ms = 50;
  fe.kill_at = 8000;  // 0.4 s: synchronised (sync_s = 0.04 s) and running with the gates on
  fe.dead_ns = 200'000'000;
  ArmMallocGuardOnTheRtThread(b.s.o);
  const app::RtSummary r = b.Run();
  ASSERT_EQ(r.trip.cause, control::TripCause::kMeasurementTimeout) << control::Describe(r.trip);
  // The 10th 5 ms wait after the last measurement: 50 ms of silence, exactly the limit.
  EXPECT_DOUBLE_EQ(r.trip.value, 50.0);
  EXPECT_DOUBLE_EQ(r.trip.limit, 50.0);
  EXPECT_EQ(r.trip.sample, 7999u);  // the last sample it had
  EXPECT_EQ(r.meas_timeouts, 1u);
  EXPECT_EQ(r.sessions, 2u);
  EXPECT_EQ(r.samples, 12000u);
  EXPECT_EQ(b.stalls, 40u);  // 200 ms of silence in 5 ms waits
  EXPECT_LT(FirstGatesOn(fe.cmds), 8000u) << "the gates were on before the silence";
  // Every command after the silence (to the restarted plant, whose counter starts at 0 again) has
  // the gates off: the trip is latched until an operator reset.
  EXPECT_EQ(ExpectGatesOffFrom(fe), 12000u - 8000u);
  EXPECT_EQ(fe.revived_ns - fe.killed_ns, 200'000'000);
  EXPECT_EQ(ThreadMallocGuard::Count(), 0u) << "heap calls on the RT thread (silence, trip, new stream)";
}

TEST(RtWatchdog, LockStepSilenceOneWaitShorterThanTheTimeoutDoesNotTrip) {
  FakeTimeBench b(true, 5'000'000, 12000);
  ScriptedFrontEnd& fe = b.fe;
  b.s.o.rt.lockstep_meas_timeout_ms = 50;
  fe.kill_at = 8000;
  fe.dead_ns = 45'000'000;  // back on the 9th wait: 45 ms < 50 ms
  fe.restart_counter = false;
  const app::RtSummary r = b.Run();
  EXPECT_EQ(r.trip.cause, control::TripCause::kNone) << control::Describe(r.trip);
  EXPECT_EQ(r.meas_timeouts, 0u);
  EXPECT_EQ(r.sessions, 1u);
  EXPECT_EQ(b.stalls, 9u);
}

TEST(RtWatchdog, ACounterThatGoesBackwardsTripsAtOnceAsStale) {
  FakeTimeBench b(true, 100'000'000, 9000);
  ScriptedFrontEnd& fe = b.fe;
  fe.jump_at = 6000;
  fe.jump_by = 3001;  // the measurement of stream sample 6000 arrives as sample 2999
  const app::RtSummary r = b.Run();
  ASSERT_EQ(r.trip.cause, control::TripCause::kStaleMeasurements) << control::Describe(r.trip);
  EXPECT_DOUBLE_EQ(r.trip.value, 3000.0);  // last sample 5999 - 2999
  EXPECT_NE(control::Describe(r.trip).find("sample counter jump back = 3000 samples > 100 samples"), std::string::npos)
      << control::Describe(r.trip);
  EXPECT_EQ(r.trip.sample, 5999u);
  EXPECT_EQ(r.sessions, 2u);
  EXPECT_EQ(r.meas_timeouts, 0u);
  bool seen = false, passed = false;
  for (const auto& c : fe.cmds) {
    if (c.sample == 5999) passed = true;
    if (passed && c.sample == 2999) seen = true;  // the answer to the jumped counter
    if (seen) {
      EXPECT_FALSE(c.gates) << "sample " << c.sample;
    }
  }
  EXPECT_TRUE(seen);
  EXPECT_LT(FirstGatesOn(fe.cmds), 6000u);
}

TEST(RtWatchdog, WallClockSilenceTripsAfterExactlyTheConfiguredPeriods) {
  FakeTimeBench b(false, 1'000'000, 1200);
  ScriptedFrontEnd& fe = b.fe;
  b.s.o.rt.meas_timeout_periods = 3;
  fe.kill_at = 1000;  // 50 ms of plant time: synchronised (sync_s = 0.04 s), the gates on
  fe.dead_ns = 50'000'000;
  fe.restart_counter = false;  // the same sender, back after 50 ms: still a new stream
  ArmMallocGuardOnTheRtThread(b.s.o);
  const app::RtSummary r = b.Run();
  ASSERT_EQ(r.trip.cause, control::TripCause::kMeasurementTimeout) << control::Describe(r.trip);
  EXPECT_DOUBLE_EQ(r.trip.value, 3.0);  // 3 periods of 1 ms without a measurement
  EXPECT_DOUBLE_EQ(r.trip.limit, 3.0);
  EXPECT_EQ(r.trip.sample, 999u);
  EXPECT_EQ(r.sessions, 2u);
  EXPECT_EQ(r.overruns, 0u);
  EXPECT_EQ(r.stalls, 50u);  // the 50 periods of silence
  EXPECT_LT(FirstGatesOn(fe.cmds), 1000u) << "the gates were on before the silence";
  // During the silence the last command is re-sent (held, gates on) for exactly
  // meas_timeout_periods - 1 = 2 periods; from the trip on, every command has the gates off.
  ASSERT_GE(fe.cmds.size(), fe.killed_cmd + 3);
  EXPECT_TRUE(fe.cmds[fe.killed_cmd - 1].gates);
  EXPECT_TRUE(fe.cmds[fe.killed_cmd].gates);
  EXPECT_TRUE(fe.cmds[fe.killed_cmd + 1].gates);
  for (std::size_t i = fe.killed_cmd + 2; i < fe.cmds.size(); ++i) EXPECT_FALSE(fe.cmds[i].gates) << "command " << i;
  EXPECT_EQ(fe.cmds.size() - fe.killed_cmd, 50u + 200u);  // a command every period: 50 held / safe, 200 stepped
  EXPECT_EQ(ThreadMallocGuard::Count(), 0u) << "heap calls on the RT thread (silent periods, trip)";
}

// A stuck sample counter (the previous measurement re-sent): each repeat is answered through the
// controller, which holds its outputs; max_bad_samples = 3 in a row trip "stale measurements".
app::RtSummary RunWithRepeats(int repeats, std::vector<ScriptedFrontEnd::Cmd>* cmds) {
  FakeTimeBench b(true, 100'000'000, 7000);
  ScriptedFrontEnd& fe = b.fe;
  fe.repeat_at = 6000;  // 5999 re-sent `repeats` times before 6000
  fe.repeats = repeats;
  const app::RtSummary r = b.Run();
  *cmds = fe.cmds;
  return r;
}

TEST(RtWatchdog, ThreeRepeatedSamplesInARowTripStaleAndEveryLaterCommandIsSafe) {
  std::vector<ScriptedFrontEnd::Cmd> cmds;
  const app::RtSummary r = RunWithRepeats(3, &cmds);
  ASSERT_EQ(r.trip.cause, control::TripCause::kStaleMeasurements) << control::Describe(r.trip);
  EXPECT_DOUBLE_EQ(r.trip.value, 3.0);
  EXPECT_DOUBLE_EQ(r.trip.limit, 3.0);
  EXPECT_EQ(r.duplicates, 3u);
  EXPECT_EQ(r.sessions, 1u);
  EXPECT_EQ(r.samples, 7000u);  // repeats are answered, never stepped as samples
  // Answers: ..., 5999, then the repeats (the 3rd with the gates off), then everything off.
  std::size_t i = 0;
  while (i < cmds.size() && !(cmds[i].sample == 5999)) ++i;
  ASSERT_LT(i + 3, cmds.size());
  EXPECT_TRUE(cmds[i].gates);
  EXPECT_EQ(cmds[i + 1].sample, 5999u);
  EXPECT_TRUE(cmds[i + 1].gates) << "held over the 1st repeat";
  EXPECT_TRUE(cmds[i + 2].gates) << "held over the 2nd repeat";
  EXPECT_EQ(cmds[i + 3].sample, 5999u);
  for (std::size_t j = i + 3; j < cmds.size(); ++j) EXPECT_FALSE(cmds[j].gates) << "sample " << cmds[j].sample;
}

TEST(RtWatchdog, TwoRepeatedSamplesAreHeldAndCountedWithoutATrip) {
  std::vector<ScriptedFrontEnd::Cmd> cmds;
  const app::RtSummary r = RunWithRepeats(2, &cmds);
  EXPECT_EQ(r.trip.cause, control::TripCause::kNone) << control::Describe(r.trip);
  EXPECT_EQ(r.duplicates, 2u);
  EXPECT_EQ(r.samples, 7000u);
  EXPECT_TRUE(cmds.back().gates);
}

// The real lock-step clock and wall time: only what holds on any machine, however loaded. The
// silence (2 s) is 40x the limit, so however late the loop wakes, it trips on the silence first.
TEST(RtWatchdog, SmokeOnTheRealClockASilentPlantTripsAndEveryLaterCommandIsSafe) {
  NodeSetup s;
  s.o.rt.clock = "lockstep";
  s.o.rt.lockstep_timeout_ms = 5;
  s.o.rt.lockstep_meas_timeout_ms = 50;
  s.o.stop_after_samples = 5000;
  io::LoopbackFrontEnd lb(s.pc.params, s.o.cp.ts_s);
  ScriptedFrontEnd fe(lb, 10000);
  fe.kill_at = 3000;
  fe.dead_ns = 2'000'000'000;
  std::string err;
  app::RtNode node(s.o, fe);
  ASSERT_TRUE(node.Start(&err)) << err;
  EXPECT_EQ(node.Run(), 0);
  const app::RtSummary& r = node.summary();
  ASSERT_EQ(r.trip.cause, control::TripCause::kMeasurementTimeout) << control::Describe(r.trip);
  EXPECT_GE(r.trip.value, 50.0);
  EXPECT_EQ(r.trip.sample, 2999u);
  EXPECT_EQ(r.meas_timeouts, 1u);
  EXPECT_EQ(r.sessions, 2u);
  EXPECT_LT(FirstGatesOn(fe.cmds), 3000u);
  EXPECT_EQ(ExpectGatesOffFrom(fe), 5000u - 3000u);
}

}  // namespace
}  // namespace svoc::test
