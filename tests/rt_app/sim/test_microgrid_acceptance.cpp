// The microgrid acceptance as simulator runs of scenarios/microgrid/ (README "Microgrid"): N S-VOC
// controllers, one per inverter branch with its own rating, against the N-branch plant. Limits are
// the criteria's own: +-5 % of Vn = 50 V, the droop band, +-5 % sharing, the ANSI 25 windows,
// sqrt2 Imax; no tolerance is taken from what a run printed.
#include <gtest/gtest.h>

#include <cmath>

#include "rt_app/sim/runner.hpp"
#include "tests/support/microgrid_test_util.hpp"

namespace svoc {
namespace {

using test::BusWindow;
using test::RunShipped;
using test::ShippedConfig;

constexpr double kVn = 50.0;

void ExpectNoTrip(const sim::MicrogridRunResult& r) {
  ASSERT_TRUE(r.completed);
  for (std::size_t k = 0; k < r.inverters.size(); ++k) {
    EXPECT_TRUE(r.inverters[k].trips.empty()) << "inverter " << k + 1 << ": " << r.inverters[k].trips[0].detail;
  }
}

// Every phase's one-cycle bus rms inside +-5 % of Vn over the window.
void ExpectBusWithin5Pct(const sim::BusWindowMetrics& w) {
  for (int x = 0; x < 3; ++x) {
    EXPECT_GE(w.v_rms_min_v[x], 0.95 * kVn) << w.name << " phase " << char('a' + x);
    EXPECT_LE(w.v_rms_max_v[x], 1.05 * kVn) << w.name << " phase " << char('a' + x);
  }
}

double Imax(const sim::MicrogridRunResult& r, std::size_t k) {
  return ShippedConfig().cp.loop.i_max_rms_a * r.rating_va[k] / ShippedConfig().cp.s_rated_va;
}

TEST(MicrogridAcceptance, OneInverterIslandedWith600WHoldsThePccWithin5PctAndTheFrequencyInTheDroopBand) {
  const auto& c = RunShipped("island_load_step");
  ExpectNoTrip(c.r);
  for (const char* name : {"island_300", "island_600"}) {
    const sim::BusWindowMetrics& w = BusWindow(c.r, name);
    EXPECT_FALSE(w.breaker_closed_start);
    ExpectBusWithin5Pct(w);
    // Droop band: P >= 0 up to the rating lowers the frequency by at most droop_pct of f_n.
    const double f_lo = 50.0 * (1.0 - ShippedConfig().cp.freq.droop_pct / 100.0);
    EXPECT_GE(w.f_min_hz, f_lo) << name;
    EXPECT_LE(w.f_max_hz, 50.0) << name;
  }
  EXPECT_NEAR(BusWindow(c.r, "island_600").p_w[0], 600.0, 0.05 * 600.0);  // the island carries its load
}

TEST(MicrogridAcceptance, IslandedLoadStep300To600WIsBackWithin5PctIn100msWithoutTheCurrentLimit) {
  const auto& c = RunShipped("island_load_step");
  ExpectNoTrip(c.r);
  ASSERT_EQ(c.r.load_steps.size(), 1u);
  const sim::LoadStepMetrics& l = c.r.load_steps[0];
  ASSERT_TRUE(l.record.applied);
  ASSERT_TRUE(l.v_recovery_s.has_value()) << "the bus voltage never came back within +-5 %";
  EXPECT_LE(*l.v_recovery_s, 0.100);
  EXPECT_EQ(c.r.limiting_samples[0], 0u) << "the current limiter was active";
  EXPECT_LT(c.r.inverters[0].metrics.i_inst_max_a, std::sqrt(2.0) * Imax(c.r, 0));
}

TEST(MicrogridAcceptance, TwoEqualInvertersIslandedShareActivePowerWithin5Pct) {
  const auto& c = RunShipped("island_two_equal");
  ExpectNoTrip(c.r);
  const sim::BusWindowMetrics& w = BusWindow(c.r, "island");
  ExpectBusWithin5Pct(w);
  for (double e : w.p_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
}

TEST(MicrogridAcceptance, InvertersRated2To1IslandedShareActivePower2To1Within5Pct) {
  const auto& c = RunShipped("island_two_ratings_2to1");
  ExpectNoTrip(c.r);
  const sim::BusWindowMetrics& w = BusWindow(c.r, "island");
  ExpectBusWithin5Pct(w);
  EXPECT_NEAR(w.rating_share[0], 2.0 / 3.0, 1e-12);
  for (double e : w.p_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
}

TEST(MicrogridAcceptance, ASecondInverterStartedIntoTheIslandSynchronisesAndPicksUpItsShareWithoutATrip) {
  const auto& c = RunShipped("island_second_start");
  ExpectNoTrip(c.r);
  EXPECT_NEAR(BusWindow(c.r, "one_inverter").p_share[0], 1.0, 1e-9);
  const sim::BusWindowMetrics& w = BusWindow(c.r, "shared");
  ExpectBusWithin5Pct(w);
  for (double e : w.p_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
  for (std::size_t k = 0; k < 2; ++k) EXPECT_LE(c.r.inverters[k].metrics.i_inst_max_a, std::sqrt(2.0) * Imax(c.r, k));
}

TEST(MicrogridAcceptance, UnbalancedIslandedLoadsKeepEveryPhaseWithin5Pct) {
  for (const char* name : {"island_unbalanced_211", "island_single_phase"}) {
    SCOPED_TRACE(name);
    const auto& c = RunShipped(name);
    ExpectNoTrip(c.r);
    ExpectBusWithin5Pct(BusWindow(c.r, "island"));
  }
}

TEST(MicrogridAcceptance, GridLossAt600WExportIslandsWithoutATripAndKeepsTheLoad) {
  const auto& c = RunShipped("grid_loss_reconnect");
  ExpectNoTrip(c.r);
  ASSERT_GE(c.r.breaker.size(), 1u);
  EXPECT_EQ(c.r.breaker[0].record.outcome, "opened");
  const sim::BusWindowMetrics& w = BusWindow(c.r, "island");
  ExpectBusWithin5Pct(w);
  EXPECT_NEAR(w.p_w[0], 300.0, 0.05 * 300.0);  // the 300 W local load, now from the inverter alone
  for (int x = 0; x < 3; ++x) EXPECT_LE(c.r.inverters[0].metrics.i_rms_max_a[x], Imax(c.r, 0));
  EXPECT_LE(c.r.inverters[0].metrics.i_inst_max_a, std::sqrt(2.0) * Imax(c.r, 0));
}

TEST(MicrogridAcceptance, ReconnectionIsRefusedWithTheReasonWhileTheSyncCheckFails) {
  const auto& c = RunShipped("grid_loss_reconnect");
  ASSERT_EQ(c.r.breaker.size(), 3u);
  const sim::BreakerRecord& r = c.r.breaker[1].record;
  EXPECT_EQ(r.outcome, "refused");
  EXPECT_TRUE(r.ok);  // the scenario expects the refusal
  ASSERT_TRUE(r.sync.valid);
  EXPECT_GT(std::abs(r.sync.df_hz), 0.1);  // the island runs at its droop frequency
  EXPECT_NE(r.detail.find("|df| = "), std::string::npos) << r.detail;
  EXPECT_NE(r.detail.find("> 0.100 Hz"), std::string::npos) << r.detail;
}

TEST(MicrogridAcceptance, ResynchronisedReconnectionClosesInsideTheAnsi25WindowsWithPeakCurrentBelowSqrt2Imax) {
  const auto& c = RunShipped("grid_loss_reconnect");
  ExpectNoTrip(c.r);
  ASSERT_EQ(c.r.breaker.size(), 3u);
  const sim::BreakerMetrics& b = c.r.breaker[2];
  ASSERT_EQ(b.record.outcome, "closed") << b.record.detail;
  ASSERT_TRUE(b.record.sync.valid);
  EXPECT_LE(std::abs(b.record.sync.df_hz), 0.1);
  EXPECT_LE(std::abs(b.record.sync.dphi_deg), 10.0);
  EXPECT_LE(b.record.sync.dv_pct, 5.0);
  EXPECT_LE(b.i_peak_after_a[0], std::sqrt(2.0) * Imax(c.r, 0));
  EXPECT_TRUE(BusWindow(c.r, "run").breaker_closed_end);
  EXPECT_TRUE(c.r.ok) << (c.r.failures.empty() ? "" : c.r.failures[0]);
}

// One inverter, breaker closed, no extra load: the microgrid run of a paper case is the single-inverter
// run, sample for sample (the N-branch plant is the single plant bit for bit; the controller's island
// blocks are inactive while the breaker is closed).
TEST(MicrogridAcceptance, OneBranchMicrogridRunOfAPaperCaseEqualsTheSingleInverterRunExactly) {
  const auto& cfg = ShippedConfig();
  sim::Scenario sc = sim::LoadScenario(std::string(SVOC_SOURCE_DIR) + "/scenarios/paper/fig11_fault_a_0p1.toml", cfg.cp);
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kExact;
  const sim::RunResult single = sim::RunScenario(sc, cfg.cp, cfg.pc.params, opt);
  sc.microgrid.present = true;
  sc.microgrid.inverters.push_back(sim::MicrogridInverter{});
  sc.microgrid.inverters[0].rating_va = cfg.cp.s_rated_va;
  const sim::MicrogridRunResult mg = sim::RunMicrogrid(sc, cfg.cp, cfg.pc, opt);
  ASSERT_EQ(mg.inverters.size(), 1u);
  const sim::RunResult& r = mg.inverters[0];
  ASSERT_EQ(r.metrics.windows.size(), single.metrics.windows.size());
  for (std::size_t i = 0; i < r.metrics.windows.size(); ++i) {
    for (int x = 0; x < 3; ++x) {
      EXPECT_EQ(r.metrics.windows[i].p_mean_w[x], single.metrics.windows[i].p_mean_w[x]);
      EXPECT_EQ(r.metrics.windows[i].q_mean_var[x], single.metrics.windows[i].q_mean_var[x]);
      EXPECT_EQ(r.metrics.windows[i].i_peak_max_a[x], single.metrics.windows[i].i_peak_max_a[x]);
    }
  }
  ASSERT_EQ(r.verdicts.size(), single.verdicts.size());
  for (std::size_t i = 0; i < r.verdicts.size(); ++i) {
    EXPECT_EQ(r.verdicts[i].ok, single.verdicts[i].ok) << r.verdicts[i].criterion;
    if (std::isfinite(single.verdicts[i].value)) {
      EXPECT_EQ(r.verdicts[i].value, single.verdicts[i].value);
    }
  }
  EXPECT_EQ(r.ok, single.ok);
}

}  // namespace
}  // namespace svoc
