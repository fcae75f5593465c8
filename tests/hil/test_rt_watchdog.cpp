// svoc-rt's measurement watchdog and stream handling (rt_node.cpp), in-process: the real RtNode and
// cyclic runner on their RT thread, the virtual plant in the loopback front end, and between them a
// scripted front end that makes the "plant" go silent, come back with its counter restarted, or
// jump its counter backwards. What must happen (docs/RELIABILITY.md):
//   * silent for lockstep_meas_timeout_ms (lock-step) / meas_timeout_periods periods (wall clock)
//     -> latched "measurement timeout" trip, every command from then on has the gates off;
//   * the sender comes back -> a new stream (sessions + 1), the trip stays latched (no automatic
//     restart: only an operator reset, tested over LCM in test_hil_faults.cpp);
//   * a counter that goes backwards without a silence (a sender that restarted faster than the
//     watchdog) -> latched "stale measurements" trip at once.
#include <gtest/gtest.h>

#include <time.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "app/rt_node.hpp"
#include "config/controller_config.hpp"
#include "io_drivers/loopback/loopback_frontend.hpp"
#include "model/plant_config.hpp"
#include "runtime/monotonic.hpp"

namespace svoc::test {
namespace {

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

// Forwards to the loopback plant; applies the script; records every command it is given.
class ScriptedFrontEnd final : public io::FrontEnd {
 public:
  explicit ScriptedFrontEnd(io::FrontEnd& inner, std::size_t max_cmds) : in_(inner) { cmds.reserve(max_cmds); }
  // Script: at stream sample `kill_at` the sender goes silent for `dead_ns`, then resumes with its
  // counter restarted at 0 (`restart_counter`) or continuing. At stream sample `jump_at` the counter
  // jumps back by `jump_by` (no silence).
  std::uint64_t kill_at = kNever, jump_at = kNever, jump_by = 0;
  std::int64_t dead_ns = 0;
  bool restart_counter = true;
  struct Cmd {
    std::uint64_t sample;
    bool gates;
    std::int64_t t_ns;
  };
  std::vector<Cmd> cmds;
  std::int64_t killed_ns = 0, revived_ns = 0;

  bool Open(std::string*) override { return true; }
  void Close() override {}
  bool Read(io::Measurement* m) noexcept override {
    if (Dead()) return false;
    if (!held_) {
      if (!in_.Read(&held_m_)) return false;
      held_ = true;
      const std::uint64_t s = held_m_.sample - offset_;
      if (s == kill_at && killed_ns == 0) {
        killed_ns = rt::MonotonicNs();
        dead_until_ = killed_ns + dead_ns;
        if (restart_counter) offset_ = held_m_.sample;  // the "new plant" starts at 0
        return false;
      }
      if (s == jump_at) offset_ += jump_by;
    }
    if (killed_ns && !revived_ns) revived_ns = rt::MonotonicNs();
    *m = held_m_;
    m->sample = held_m_.sample - offset_;
    held_ = false;
    return true;
  }
  bool Write(const io::Command& c) noexcept override {
    if (cmds.size() < cmds.capacity()) cmds.push_back({c.sample, c.gates_enabled, rt::MonotonicNs()});
    io::Command raw = c;
    raw.sample = c.sample + offset_;
    return in_.Write(raw);
  }
  bool WaitReadable(std::int64_t timeout_ns) noexcept override {
    if (Dead()) {
      const std::int64_t left = std::min(timeout_ns, dead_until_ - rt::MonotonicNs());
      if (left > 0) {
        const timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
        nanosleep(&ts, nullptr);
      }
      return false;
    }
    return held_ || in_.WaitReadable(timeout_ns);
  }
  const io::FrontEndStats& stats() const noexcept override { return in_.stats(); }
  const char* name() const noexcept override { return "scripted"; }

 private:
  bool Dead() const noexcept { return dead_until_ != 0 && rt::MonotonicNs() < dead_until_; }
  io::FrontEnd& in_;
  io::Measurement held_m_{};
  bool held_ = false;
  std::uint64_t offset_ = 0;
  std::int64_t dead_until_ = 0;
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

TEST(RtWatchdog, LockStepSilenceTripsAfterTheTimeoutAndARestartedPlantStaysSafe) {
  NodeSetup s;
  s.o.rt.clock = "lockstep";
  s.o.rt.lockstep_timeout_ms = 5;
  s.o.rt.lockstep_meas_timeout_ms = 50;
  s.o.stop_after_samples = 12000;
  io::LoopbackFrontEnd lb(s.pc.params, s.o.cp.ts_s);
  ScriptedFrontEnd fe(lb, 20000);
  fe.kill_at = 8000;  // 0.4 s: synchronised (sync_s = 0.04 s) and running with the gates on
  fe.dead_ns = 200'000'000;
  std::string err;
  app::RtNode node(s.o, fe);
  ASSERT_TRUE(node.Start(&err)) << err;
  node.Run();
  const app::RtSummary& r = node.summary();
  ASSERT_EQ(r.trip.cause, control::TripCause::kMeasurementTimeout) << control::Describe(r.trip);
  // Detected on the first 5 ms wait that ends after 50 ms of silence.
  EXPECT_GE(r.trip.value, 50.0);
  EXPECT_LT(r.trip.value, 200.0);  // well before the sender came back
  EXPECT_DOUBLE_EQ(r.trip.limit, 50.0);
  EXPECT_EQ(r.trip.sample, 7999u);  // the last sample it had
  EXPECT_EQ(r.meas_timeouts, 1u);
  EXPECT_EQ(r.sessions, 2u);
  EXPECT_LT(FirstGatesOn(fe.cmds), 8000u) << "the gates were on before the silence";
  // Every command after the silence (to the restarted plant, whose counter starts at 0 again) has
  // the gates off: the trip is latched until an operator reset.
  std::size_t after = 0;
  for (const auto& c : fe.cmds) {
    if (c.t_ns < fe.killed_ns) continue;
    ++after;
    EXPECT_FALSE(c.gates) << "sample " << c.sample;
  }
  EXPECT_GE(after, 12000u - 8000u);
  EXPECT_GT(fe.revived_ns, fe.killed_ns);
}

TEST(RtWatchdog, ACounterThatGoesBackwardsTripsAtOnceAsStale) {
  NodeSetup s;
  s.o.rt.clock = "lockstep";
  s.o.stop_after_samples = 9000;
  io::LoopbackFrontEnd lb(s.pc.params, s.o.cp.ts_s);
  ScriptedFrontEnd fe(lb, 20000);
  fe.jump_at = 6000;
  fe.jump_by = 3001;  // the measurement of stream sample 6000 arrives as sample 2999
  std::string err;
  app::RtNode node(s.o, fe);
  ASSERT_TRUE(node.Start(&err)) << err;
  node.Run();
  const app::RtSummary& r = node.summary();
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
  NodeSetup s;
  s.o.rt.clock = "wallclock";
  s.o.rt.period_ns = 1'000'000;  // 1 ms: an unloaded-host-proof period; the count is what is tested
  s.o.rt.meas_timeout_periods = 3;
  s.o.rt.max_consecutive_overruns = 1000;
  s.o.stop_after_samples = 400;
  io::LoopbackFrontEnd lb(s.pc.params, s.o.cp.ts_s);
  ScriptedFrontEnd fe(lb, 2000);
  fe.kill_at = 300;
  fe.dead_ns = 50'000'000;
  fe.restart_counter = false;  // the same sender, back after 50 ms: still a new stream
  std::string err;
  app::RtNode node(s.o, fe);
  ASSERT_TRUE(node.Start(&err)) << err;
  node.Run();
  const app::RtSummary& r = node.summary();
  ASSERT_EQ(r.trip.cause, control::TripCause::kMeasurementTimeout) << control::Describe(r.trip);
  EXPECT_DOUBLE_EQ(r.trip.value, 3.0);  // 3 periods of 1 ms without a measurement
  EXPECT_DOUBLE_EQ(r.trip.limit, 3.0);
  EXPECT_EQ(r.trip.sample, 299u);
  EXPECT_EQ(r.sessions, 2u);
  // During the silence the last command is re-sent (held) for at most meas_timeout_periods - 1 = 2
  // periods; from the trip on, every command has the gates off.
  int held_on = 0;
  bool off_seen = false;
  for (const auto& c : fe.cmds) {
    if (c.t_ns < fe.killed_ns) continue;
    if (!c.gates) off_seen = true;
    else if (off_seen) ADD_FAILURE() << "gates on again after the trip, sample " << c.sample;
    else ++held_on;
  }
  EXPECT_TRUE(off_seen);
  EXPECT_LE(held_on, 2);
}

}  // namespace
}  // namespace svoc::test
