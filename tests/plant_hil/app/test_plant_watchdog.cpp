// The virtual plant's command watchdog (wall clock), as on the gate-driver board: after
// cmd_miss_limit = 3 samples without a command the gates are off and every measurement says
// CMD_TIMEOUT; a fresh command re-enables them. The exact counts are asserted on a fake clock in
// tests/plant_hil/app/test_command_watchdog.cpp; this is the smoke test of the real thing: the plant
// node in-process on a 2 ms period over real LCM udpm (scripts/netns.sh), the test its controller:
// it answers every measurement with gates on, then stops answering (the controller killed), then
// answers again. It asserts only what holds however loaded the machine is (late answers, a
// measurement dropped by a full socket buffer): the order of events, not the sample numbers.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/measurement_t.hpp>

#include "io_drivers/board/board_protocol.hpp"
#include "plant_hil/app/plant_node.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"

namespace svoc::test {
namespace {

TEST(PlantWatchdog, SmokeOnTheWallClockASilentControllerTurnsTheGatesOffAndAnAnswerTurnsThemOn) {
  const std::string root = SVOC_SOURCE_DIR;
  const toml::table t = config::ParseFile(root + "/config/svoc.toml");
  config::TableReader r(t, root + "/config/svoc.toml");
  config::TableReader pt = r.Table("plant");
  const plant::PlantConfig pc = plant::LoadPlantConfig(pt);
  const sim::Scenario sc = sim::LoadScenario(root + "/scenarios/paper/fig09_power_step.toml");
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";

  plant_app::PlantNodeOptions po;
  po.control_url = url;
  po.lockstep = false;
  po.period_ns = 2'000'000;  // 2 ms: a period a non-RT test process on a loaded machine answers in time
  po.solver = plant::PlantSolverKind::kExact;
  po.steps = 1500;
  po.quiet = true;
  po.auth.require_auth = false;  // no grid events in this test (authentication: test_hil_lcm, test_auth)
  std::atomic<bool> stop{false};
  plant_app::PlantSummary ps;

  lcm::LCM bus(url);
  ASSERT_TRUE(bus.good());
  struct Rx {
    lcm::LCM* bus = nullptr;
    std::int64_t silent_from = 500, silent_to = 1000;  // measurement samples not answered
    std::vector<std::pair<std::int64_t, std::int32_t>> status;  // sample, board_status
    std::int64_t last_answered = -1;
    void OnMeas(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::measurement_t* m) {
      status.emplace_back(m->sample, m->board_status);
      if (m->sample >= silent_from && m->sample < silent_to) return;
      svoc_lcm::command_t c{};
      c.sample = m->sample;
      c.t_s = m->t_s;
      c.gates_enabled = true;
      bus->publish("SVOC_CMD", &c);
      last_answered = m->sample;
    }
  } rx;
  rx.bus = &bus;
  bus.subscribe("SVOC_MEAS", &Rx::OnMeas, &rx);
  std::atomic<bool> done{false};
  std::thread plant([&] {
    ps = plant_app::RunPlantNode(sc, pc.params, po, &stop);
    done = true;
  });
  // Until the plant has run its 1500 steps (stopping it earlier would be a failed run).
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!done && std::chrono::steady_clock::now() < end) bus.handleTimeout(10);
  stop = true;
  plant.join();
  ASSERT_TRUE(ps.error.empty() || ps.ok) << ps.error;
  // Timeouts happen during the silence, and the gates come back with the answers after it.
  bool timeout_in_silence = false, fresh_after = false;
  for (const auto& [k, st] : rx.status) {
    const bool to = st & board::status::kTripCmdTimeout;
    if (to && k > 500 && k <= 1000) timeout_in_silence = true;
    if (!to && k > 1100) fresh_after = true;
  }
  EXPECT_TRUE(timeout_in_silence);
  EXPECT_TRUE(fresh_after);
  EXPECT_GE(ps.cmd_timeouts, 1u);
  EXPECT_GE(ps.cmd_timeout_samples, 1u);
  EXPECT_LT(ps.cmd_timeout_samples, 1500u);
}


// svoc-plant's wall-clock loop runs on rt::CyclicRunner: on a fake clock (no sleeping; a scripted
// wake-up latency per cycle) its deadline and overrun accounting is exact. A cycle that wakes
// 120 us (2.4 periods of 50 us) late ends after the next deadline: one overrun, and the periods it
// overlapped, (120 - 50) / 50 + 1 = 2, are skipped, not caught up. Every sample is still stepped.
class ScriptedClock final : public rt::PeriodicClock {
 public:
  explicit ScriptedClock(std::int64_t period_ns) : PeriodicClock(period_ns, nullptr) {}
  std::int64_t NowNs() const noexcept override { return now_; }
  std::vector<std::int64_t> late_ns;  // wake-up latency per cycle (0 when exhausted)

 protected:
  void SleepUntil(std::int64_t deadline_ns) noexcept override {
    const std::int64_t lat = n_ < late_ns.size() ? late_ns[n_] : 0;
    ++n_;
    if (now_ < deadline_ns + lat) now_ = deadline_ns + lat;
  }

 private:
  std::int64_t now_ = 1'000'000'000;
  std::size_t n_ = 0;
};

TEST(PlantWallClock, OnAFakeClockLateCyclesAreOverrunsWhosePeriodsAreSkippedAndEverySampleIsStepped) {
  const std::string root = SVOC_SOURCE_DIR;
  const toml::table t = config::ParseFile(root + "/config/svoc.toml");
  config::TableReader r(t, root + "/config/svoc.toml");
  config::TableReader pt = r.Table("plant");
  const plant::PlantConfig pc = plant::LoadPlantConfig(pt);
  const sim::Scenario sc = sim::LoadScenario(root + "/scenarios/paper/fig09_power_step.toml");
  constexpr std::int64_t kPeriod = 50'000;
  ScriptedClock clock(kPeriod);
  clock.late_ns.assign(100, 0);
  for (const std::size_t k : {10u, 20u, 30u}) clock.late_ns[k] = 120'000;
  clock.late_ns[40] = 49'000;  // late, but it ends before the next deadline: no overrun

  plant_app::PlantNodeOptions po;
  po.control_url = "udpm://239.255.76.67:7667?ttl=0";
  po.lockstep = false;
  po.period_ns = kPeriod;
  po.clock = &clock;
  po.solver = plant::PlantSolverKind::kExact;
  po.steps = 100;
  po.quiet = true;
  po.auth.require_auth = false;
  const plant_app::PlantSummary ps = plant_app::RunPlantNode(sc, pc.params, po);
  ASSERT_TRUE(ps.ok) << ps.error;
  EXPECT_EQ(ps.steps, 100u);
  EXPECT_EQ(ps.overruns, 3u);
  EXPECT_EQ(ps.missed_deadlines, 6u);
  EXPECT_EQ(ps.wake_latency.count, 100u);
  EXPECT_DOUBLE_EQ(ps.wake_latency.max_us, 120.0);
  EXPECT_EQ(ps.cmd_timeouts, 0u);  // nothing answered: gates off before the first command, not a timeout
}

}  // namespace
}  // namespace svoc::test
