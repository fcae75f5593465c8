// The plant side of a microgrid scenario (plant_hil/playback/): the synchronism-check relay and the
// N-branch scenario plant's events (load steps, breaker, an operator's reconnection) on the sample clock.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>

#include "plant_hil/model/plant_config.hpp"
#include "plant_hil/playback/microgrid_player.hpp"
#include "plant_hil/playback/sync_check.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc {
namespace {

const char* kBase = R"(
name = "mg"
duration_s = 2.0
[initial]
p_total_w = 0.0
)";

std::string With(const std::string& extra) { return std::string(kBase) + extra; }

// The shipped [plant] table (config/svoc.toml).
const plant::PlantConfig& ShippedPlant() {
  static const plant::PlantConfig c = [] {
    const std::string path = std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml";
    const toml::table root = config::ParseFile(path);
    config::TableReader r(root, path);
    config::TableReader pt = r.Table("plant");
    return plant::LoadPlantConfig(pt);
  }();
  return c;
}

// Two sinusoids: the grid side 0.05 Hz faster, 8 deg ahead at t = 0 and 3 % higher. The reading after
// one second: slip 0.05 Hz, amplitude 3 %, angle 8 + 360 * 0.05 * (1 - 0.01) = 25.82 deg (the one-cycle DFT
// reads the mean over the last cycle, centred 10 ms back; a 50.05 Hz signal's ripple in it is 0.05/50 of
// the amplitude, so 1e-3 relative tolerances suffice).
TEST(SyncCheck, ReadsTheSlipTheAngleAndTheAmplitudeDifferenceOfTwoSinusoids) {
  const double ts = 50e-6, vn = 50.0;
  sim::SyncCheck chk(sim::SyncCheckSpec{}, ts, 50.0, vn);
  const double deg = std::numbers::pi / 180.0;
  const int n = static_cast<int>(std::lround(1.0 / ts));
  for (int k = 0; k <= n; ++k) {
    const double t = k * ts;
    std::array<double, 3> vb{}, vg{};
    for (int x = 0; x < 3; ++x) {
      const double sh = -2.0 * std::numbers::pi * x / 3.0;
      vb[x] = std::sqrt(2.0) * vn * std::cos(2.0 * std::numbers::pi * 50.0 * t + sh);
      vg[x] = 1.03 * std::sqrt(2.0) * vn * std::cos(2.0 * std::numbers::pi * 50.05 * t + 8.0 * deg + sh);
    }
    chk.Add(vb, vg);
  }
  const sim::SyncReading& r = chk.reading();
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.df_hz, 0.05, 1e-3);
  EXPECT_NEAR(r.dphi_deg, 8.0 + 360.0 * 0.05 * 0.99, 0.03);
  EXPECT_NEAR(r.dv_pct, 3.0, 0.05);
  EXPECT_FALSE(chk.InWindow());  // 25.8 deg > 10 deg
  EXPECT_NE(chk.Describe().find("|dphi| = 25.8 deg > 10.0 deg"), std::string::npos) << chk.Describe();
}

TEST(SyncCheck, HasNoReadingWhileASideIsDead) {
  sim::SyncCheck chk(sim::SyncCheckSpec{}, 50e-6, 50.0, 50.0);
  for (int k = 0; k < 2000; ++k) {
    const double t = k * 50e-6;
    const double v = std::sqrt(2.0) * 50.0 * std::cos(2.0 * std::numbers::pi * 50.0 * t);
    chk.Add({v, v, v}, {0.0, 0.0, 0.0});
  }
  EXPECT_FALSE(chk.reading().valid);
  EXPECT_FALSE(chk.InWindow());
}

TEST(MicrogridScenarioPlant, AppliesLoadStepsAndBreakerEventsAtTheirSamplesAndRecordsThem) {
  const sim::Scenario sc = sim::ParseScenario(With(R"(
[microgrid]
[[microgrid.inverter]]
rating_va = 1000.0
[[microgrid.load]]
load_a = { enabled = false }
[[breaker]]
t_s = 0.01
action = "open"
interrupt = "forced"
[[breaker]]
t_s = 0.02
action = "reconnect"
timeout_s = 0.05
expect = "refused"
[[load_step]]
t_s = 0.005
bank = 2
load_a = { r_ohm = 25.0, l_h = 2e-3 }
)"), "s.toml");
  sim::MicrogridScenarioPlant p(sc, ShippedPlant(), plant::PlantSolverKind::kExact, 0.0);
  plant::NetworkInputs off{};
  for (auto& b : off.branch) b.gates_enabled = false;
  bool open_seen = false;
  for (int k = 0; k < 2000; ++k) {
    const plant::NetworkMeasurements m = p.Measure();
    EXPECT_EQ(m.sample, static_cast<std::uint64_t>(k));
    if (k == 199) {
      EXPECT_TRUE(m.breaker_closed);
    }
    if (k == 200) open_seen = !m.breaker_closed;
    ASSERT_EQ(p.Step(off), plant::StepStatus::kOk);
  }
  EXPECT_TRUE(open_seen);
  ASSERT_EQ(p.load_records().size(), 1u);
  EXPECT_TRUE(p.load_records()[0].applied);
  EXPECT_TRUE(p.plant().model().load(1, 0).enabled);
  ASSERT_EQ(p.records().size(), 2u);
  EXPECT_EQ(p.records()[0].outcome, "opened");
  // The island is dead (gates off): no valid reading, so the reconnection is refused at its timeout.
  EXPECT_EQ(p.records()[1].outcome, "refused");
  EXPECT_NEAR(p.records()[1].t_done_s, 0.07, 1e-9);
  EXPECT_TRUE(p.records()[1].ok);  // expected
  EXPECT_NE(p.records()[1].detail.find("no valid reading"), std::string::npos) << p.records()[1].detail;
}

// An operator's reconnection (svoc-fault reconnect through svoc-plant) on the sample clock: not armed
// while the breaker is closed; armed once it is open (resync requested); with a dead island (gates
// off, no valid reading) refused exactly at operator_timeout_s with the reading, taken once, and
// never among the scenario's records; a second request while one is pending is not armed; a
// cancellation refuses it with its reason.
TEST(MicrogridScenarioPlant, AnOperatorReconnectIsArmedWhileOpenAndRefusedAtItsTimeoutOrWhenCancelled) {
  const sim::Scenario sc = sim::ParseScenario(With(R"(
[microgrid]
[[microgrid.inverter]]
rating_va = 1000.0
[microgrid.sync_check]
operator_timeout_s = 0.03
[[breaker]]
t_s = 0.01
action = "open"
interrupt = "forced"
)"), "s.toml");
  EXPECT_DOUBLE_EQ(sc.microgrid.sync.operator_timeout_s, 0.03);
  sim::MicrogridScenarioPlant p(sc, ShippedPlant(), plant::PlantSolverKind::kExact, 0.0);
  plant::NetworkInputs off{};
  for (auto& b : off.branch) b.gates_enabled = false;
  const auto step_to = [&](int k_end) {
    while (static_cast<int>(p.sample()) < k_end) {
      p.Measure();
      ASSERT_EQ(p.Step(off), plant::StepStatus::kOk);
    }
  };
  EXPECT_FALSE(p.RequestReconnect());  // closed: nothing to reconnect
  step_to(400);                        // opened at sample 200
  ASSERT_TRUE(p.RequestReconnect());   // armed at sample 400 (t = 0.02 s)
  EXPECT_TRUE(p.operator_pending());
  EXPECT_TRUE(p.resync_requested());
  EXPECT_FALSE(p.RequestReconnect());  // one at a time
  std::optional<sim::OperatorReconnectOutcome> o;
  int decided_at = -1;
  for (int k = 400; k < 1500 && !o; ++k) {
    p.Measure();
    o = p.TakeOperatorOutcome();
    if (o) decided_at = k;
    ASSERT_EQ(p.Step(off), plant::StepStatus::kOk);
  }
  ASSERT_TRUE(o.has_value());
  EXPECT_NEAR(decided_at, 1000, 1);  // 0.02 s + 0.03 s = 0.05 s = sample 1000 (+-1: the deadline in floating point)
  EXPECT_FALSE(o->closed);
  EXPECT_NE(o->detail.find("no valid reading"), std::string::npos) << o->detail;
  EXPECT_FALSE(p.TakeOperatorOutcome().has_value());  // taken once
  EXPECT_FALSE(p.operator_pending());
  EXPECT_FALSE(p.resync_requested());
  EXPECT_FALSE(p.plant().Measure().breaker_closed);
  ASSERT_EQ(p.records().size(), 1u);  // the scenario's open only
  ASSERT_TRUE(p.RequestReconnect());
  p.CancelOperatorReconnect("cancelled: the operator opened the breaker");
  o = p.TakeOperatorOutcome();
  ASSERT_TRUE(o.has_value());
  EXPECT_FALSE(o->closed);
  EXPECT_EQ(o->detail, "cancelled: the operator opened the breaker");
  EXPECT_FALSE(p.operator_pending());
}

}  // namespace
}  // namespace svoc
