// The split control in the simulator (label integration): the board's core (BoardCore trips, BoardQsg,
// SplitLoop in float32) every sample on the SUNDIALS plant, the host half (control::SplitHost) at the
// exchange rate the bus allows, the wire's quantisation and frame loss (rt_app/sim/split_bench.hpp,
// docs/CONTROL_DESIGN.md section 13).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "plant_hil/model/plant_config.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/sim/runner.hpp"

namespace svoc::test {
namespace {

std::string Root() { return SVOC_SOURCE_DIR; }

struct Config {
  control::ControllerParams cp;
  plant::PlantParams pp;
};

const Config& Cfg() {
  static const Config c = [] {
    const std::string path = Root() + "/config/svoc.toml";
    const toml::table root = config::ParseFile(path);
    config::TableReader r(root, path);
    config::TableReader ct = r.Table("controller");
    config::TableReader pt = r.Table("plant");
    return Config{config::LoadControllerParams(ct), plant::LoadPlantConfig(pt).params};
  }();
  return c;
}

sim::SplitLinkOptions Link(const std::string& spec) {
  sim::SplitLinkOptions o;
  o.mode = sim::SplitLinkOptions::Mode::kAuto;  // svoc-sim's default: the mode the link's delay allows
  std::string err;
  EXPECT_TRUE(board::ParseLinkSpec(spec, &o.link, &err)) << err;
  return o;
}

sim::RunResult RunSplit(const std::string& scenario, const sim::SplitLinkOptions& link, bool trace = false) {
  const sim::Scenario sc = sim::LoadScenario(Root() + "/scenarios/paper/" + scenario + ".toml");
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kArkode;
  opt.split = link;
  opt.keep_trace = trace;
  return sim::RunScenario(sc, Cfg().cp, Cfg().pp, opt);
}

std::string Failures(const sim::RunResult& r) {
  std::string s;
  for (const auto& l : sim::FailureLines(r)) s += "\n  " + l;
  return s;
}

TEST(SplitLink, EveryPaperScenarioPassesItsAcceptanceOverCanFdOneFive) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(Root() + "/scenarios/paper")) {
    if (e.path().extension() != ".toml") continue;
    const sim::RunResult r = RunSplit(e.path().stem().string(), Link("canfd:1M/5M"));
    ASSERT_TRUE(r.split.has_value());
    EXPECT_EQ(r.split->divider, 8);
    EXPECT_EQ(r.split->delay_samples, 16);
    EXPECT_EQ(r.split->mode, "slow-on-host");  // FD 1/5's slow path (1.0 ms) is within the budget
    EXPECT_TRUE(r.completed) << e.path();
    EXPECT_TRUE(r.ok) << e.path() << Failures(r);
    EXPECT_EQ(r.split->board_trips, 0u) << e.path();
    // Gates stay off until the first reference takes over at n0 = 0 + D; never stale afterwards.
    EXPECT_EQ(r.split->stale_samples, 16u) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 10);
}

// Classic CAN 1 Mbit/s: 513 Hz, D = 41 (a slow path of 3.0 ms, beyond the regulator's tolerance on
// the host): the exchange choice puts the voltage regulator on the board (section 13.9).
TEST(SplitLink, EveryPaperScenarioPassesItsAcceptanceOverClassicCanWithTheRegulatorOnTheBoard) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(Root() + "/scenarios/paper")) {
    if (e.path().extension() != ".toml") continue;
    const sim::RunResult r = RunSplit(e.path().stem().string(), Link("can:1M"));
    ASSERT_TRUE(r.split.has_value());
    EXPECT_EQ(r.split->divider, 39);
    EXPECT_EQ(r.split->delay_samples, 41);
    EXPECT_EQ(r.split->mode, "regulator-on-board");
    EXPECT_TRUE(r.completed) << e.path();
    EXPECT_TRUE(r.ok) << e.path() << Failures(r);
    EXPECT_TRUE(r.trips.empty()) << e.path();
    EXPECT_EQ(r.split->board_trips, 0u) << e.path();
    EXPECT_EQ(r.split->stale_samples, 41u) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 10);
}

TEST(SplitLink, TwoRunsWithTheSameSeedAndLossAreBitIdentical) {
  sim::SplitLinkOptions l = Link("canfd:1M/5M");
  l.loss_up = l.loss_down = 0.01;
  l.seed = 42;
  const sim::RunResult a = RunSplit("fig11_fault_a_0p1", l, true);
  const sim::RunResult b = RunSplit("fig11_fault_a_0p1", l, true);
  ASSERT_EQ(a.trace.t_s.size(), b.trace.t_s.size());
  ASSERT_GT(a.trace.t_s.size(), 60000u);
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.trace.t_s.size(); ++k) {
    for (int x = 0; x < 3; ++x) {
      differ += a.trace.p_w[k][x] != b.trace.p_w[k][x] || a.trace.q_var[k][x] != b.trace.q_var[k][x] ||
                a.trace.i_rms_a[k][x] != b.trace.i_rms_a[k][x];
    }
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(a.split->lost_up, b.split->lost_up);
  EXPECT_EQ(a.split->lost_down, b.split->lost_down);
  // Another seed loses other frames: the draws do depend on it.
  l.seed = 43;
  const sim::RunResult c = RunSplit("fig11_fault_a_0p1", l);
  EXPECT_NE(c.split->lost_up * 100000 + c.split->lost_down, a.split->lost_up * 100000 + a.split->lost_down);
}

TEST(SplitLink, OnePercentLossOfEitherDirectionTripsNothingAndIsCounted) {
  for (const char* spec : {"canfd:1M/5M", "can:1M"}) {
    for (int dir = 0; dir < 2; ++dir) {
      sim::SplitLinkOptions l = Link(spec);
      (dir == 0 ? l.loss_up : l.loss_down) = 0.01;
      const sim::RunResult r = RunSplit("fig11_fault_a_0p1", l);
      ASSERT_TRUE(r.split.has_value());
      const double n = static_cast<double>(r.split->exchanges);
      const double lost = static_cast<double>(dir == 0 ? r.split->lost_up : r.split->lost_down);
      // Binomial(n, 0.01): within 5 standard deviations of n / 100.
      EXPECT_NEAR(lost, 0.01 * n, 5.0 * std::sqrt(n * 0.01 * 0.99)) << spec << " dir " << dir;
      EXPECT_EQ(dir == 0 ? r.split->lost_down : r.split->lost_up, 0u);
      EXPECT_TRUE(r.trips.empty()) << spec << " dir " << dir << Failures(r);
      EXPECT_EQ(r.split->board_trips, 0u);
      EXPECT_TRUE(r.ok) << spec << " dir " << dir << Failures(r);
    }
  }
}

TEST(SplitLink, AReferenceLostWithinTheHoldLimitIsHeldAndALongerOutageGoesStaleWithTheGatesOff) {
  // Over FD 1/5 (N = 8, D = 16, hold 3 exchanges = 24 samples): m references lost in a row leave the
  // last one in force for (m + 1) N samples after its n0; it is stale beyond 3 N, i.e. for
  // (m - 2) N - 1 samples (none for m <= 2). The start adds its D = 16 samples before the first n0.
  for (int m : {1, 2, 3, 10}) {
    sim::SplitLinkOptions l = Link("canfd:1M/5M");
    l.outage_down_t0_s = 0.5 - 1e-6;                 // from the exchange at sample 10000 (1250 x 8)
    l.outage_down_s = (m * 8 - 0.5) * 50e-6;          // m exchanges
    const sim::RunResult r = RunSplit("fig09_power_step", l);
    ASSERT_TRUE(r.split.has_value());
    EXPECT_EQ(r.split->lost_down, static_cast<std::uint64_t>(m));
    const std::uint64_t stale = m <= 2 ? 0u : static_cast<std::uint64_t>((m - 2) * 8 - 1);
    EXPECT_EQ(r.split->stale_samples, 16u + stale) << "m = " << m;
    EXPECT_TRUE(r.trips.empty()) << "m = " << m << Failures(r);
    if (m <= 2) {
      EXPECT_TRUE(r.ok) << "m = " << m << Failures(r);
    }
  }
}

}  // namespace
}  // namespace svoc::test
