// Closed-loop acceptance on the paper's cases (label `integration`): controller + SUNDIALS plant in one
// process, lock-step at Ts, scenario files from scenarios/paper/. P* = 600 W (200 W per phase) unless
// stated. Thresholds are the acceptance figures; where the paper's claim does not reproduce,
// the test says so rather than bending (see README, "Paper comparison").
#include <gtest/gtest.h>

#include <map>
#include <mutex>

#include "config/controller_config.hpp"
#include "model/plant_config.hpp"
#include "sim/runner.hpp"

namespace svoc::test {
namespace {

using control::ControllerKind;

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

// Runs (once, cached) a paper scenario with a controller on the ARKODE plant.
const sim::RunResult& Simulate(const std::string& name, ControllerKind kind) {
  static std::map<std::pair<std::string, int>, sim::RunResult> cache;
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  const auto key = std::make_pair(name, static_cast<int>(kind));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  static std::map<std::string, sim::Scenario> scenarios;
  auto& sc = scenarios[name] = sim::LoadScenario(Root() + "/scenarios/paper/" + name + ".toml");
  sim::RunOptions opt;
  opt.controller = kind;
  opt.solver = plant::PlantSolverKind::kArkode;
  opt.keep_trace = true;
  auto r = sim::RunScenario(sc, Cfg().cp, Cfg().pp, opt);
  EXPECT_TRUE(r.ok) << name;
  return cache.emplace(key, std::move(r)).first->second;
}

const sim::WindowMetrics& W(const sim::RunResult& r, const std::string& name) {
  const auto* w = r.metrics.Window(name);
  if (!w) throw std::runtime_error("no window " + name);
  return *w;
}

const char* kPh = "abc";

// ---- power step ------------------------------------------------------------------------------
void CheckPowerStep(const std::string& name, double t_step, double p0, double p1) {
  const auto& r = Simulate(name, ControllerKind::kSvoc);
  const auto& tr = r.trace;
  for (int x = 0; x < 3; ++x) {
    double last_out = t_step, peak = -1e9;
    for (std::size_t k = 0; k < tr.t_s.size(); ++k) {
      if (tr.t_s[k] < t_step) continue;
      const double p = tr.p_w[k][x];
      peak = std::max(peak, p);
      if (std::abs(p - p1) > 0.02 * p1) last_out = tr.t_s[k];
    }
    EXPECT_LE(last_out - t_step, 0.300) << name << " phase " << kPh[x] << " settles to " << p1 << " W +-2 %";
    EXPECT_LE((peak - p1) / (p1 - p0), 0.25) << name << " phase " << kPh[x] << " overshoot";
    EXPECT_NEAR(W(r, "after").p_mean_w[x], p1, 0.02 * p1);
  }
}

TEST(PaperCases, PowerStep600To900WSettlesWithin300msWithoutOvershoot) {
  CheckPowerStep("fig09_power_step", 1.0, 200.0, 300.0);
}

TEST(PaperCases, PowerStep300To900WWithRlLoadSettlesWithin300ms) {
  CheckPowerStep("fig16_power_step_hw", 0.6, 100.0, 300.0);
}

// ---- 10 % sags -------------------------------------------------------------------------------
void CheckSag(const std::string& name, std::array<bool, 3> sagged) {
  const auto& r = Simulate(name, ControllerKind::kSvoc);
  const auto& pre = W(r, "pre");
  const auto& sag = W(r, "sag");
  for (int x = 0; x < 3; ++x) {
    if (sagged[x]) {
      EXPECT_GE(sag.q_mean_var[x] - pre.q_mean_var[x], 100.0) << name << " phase " << kPh[x] << " Q support";
    } else {
      EXPECT_LE(std::abs(sag.q_mean_var[x] - pre.q_mean_var[x]), 20.0) << name << " healthy " << kPh[x] << " Q";
      EXPECT_LE(std::abs(sag.p_mean_w[x] - pre.p_mean_w[x]), 0.10 * pre.p_mean_w[x])
          << name << " healthy " << kPh[x] << " P";
    }
  }
}

TEST(PaperCases, TenPercentSagOnPhaseAGetsReactiveSupportHealthyPhasesUnaffected) {
  CheckSag("fig10_sag_a_10pct", {true, false, false});
  CheckSag("fig17_sag_a_10pct_hw", {true, false, false});
}

TEST(PaperCases, TenPercentSagOnPhasesBAndCGetsReactiveSupportPhaseAUnaffected) {
  CheckSag("fig18_sag_bc_10pct_hw", {false, true, true});
}

// ---- unbalanced faults with the estimator ------------------------------------------------------
void CheckFault(const std::string& name, std::array<bool, 3> faulty) {
  const auto& r = Simulate(name, ControllerKind::kSvoc);
  const auto& late = W(r, "fault_3cyc");
  const auto& fault = W(r, "fault");
  const double i_max = Cfg().cp.loop.i_max_rms_a;
  for (int x = 0; x < 3; ++x) {
    EXPECT_LE(r.metrics.i_rms_max_a[x], 1.3 * i_max) << name << " phase " << kPh[x] << " never above 1.3 Imax";
    if (faulty[x]) {
      EXPECT_LE(late.i_rms_max_a[x], 10.5) << name << " faulty " << kPh[x] << " limited from 3 cycles on";
      EXPECT_GT(fault.q_mean_var[x], 0.0) << name << " faulty " << kPh[x] << " injects Q";
    }
  }
  // Healthy phases hold P within +-5 % of 200 W at every one-cycle value from 100 ms after the onset
  // until the clearing (0.6 s .. 2.0 s).
  for (std::size_t k = 0; k < r.trace.t_s.size(); ++k) {
    const double t = r.trace.t_s[k];
    if (t < fault.t0_s || t >= fault.t1_s) continue;
    for (int x = 0; x < 3; ++x) {
      if (faulty[x]) continue;
      ASSERT_NEAR(r.trace.p_w[k][x], 200.0, 10.0) << name << " healthy " << kPh[x] << " at t=" << t;
    }
  }
}

TEST(PaperCases, PhaseAAtTenthPuLimitedReactiveAndHealthyPhasesHoldPower) {
  CheckFault("fig11_fault_a_0p1", {true, false, false});
  CheckFault("fig19_fault_a_0p1_hw", {true, false, false});
}

TEST(PaperCases, PhasesBAndCAtTenthPuLimitedReactiveAndPhaseAHoldsPower) {
  CheckFault("fig12_fault_bc_0p1", {false, true, true});
}

TEST(PaperCases, PhasesBAndCAtFivePercentLimitedReactiveAndPhaseAHoldsPower) {
  CheckFault("fig20_fault_bc_0p05_hw", {false, true, true});
}

// ---- the comparison the paper makes -----------------------------------------------------------
TEST(PaperCases, WithoutTheEstimatorHealthyPhasesDeviateMoreThan25PercentInTheOnePhaseFault) {
  // The contrast: with the estimator the healthy phases hold 200 W +-5 % (above); without it (baseline,
  // and S-VOC with the estimator off) they are off by more than 25 %. Measured: the baseline's healthy
  // phases LOSE power (as the paper says); the S-VOC without the estimator OVER-delivers by ~+29 %
  // (the paper's "lose" does not reproduce for that variant), so the test asserts the deviation.
  const auto& with = W(Simulate("fig11_fault_a_0p1", ControllerKind::kSvoc), "fault");
  for (int x = 1; x < 3; ++x) EXPECT_NEAR(with.p_mean_w[x], 200.0, 10.0);
  for (auto kind : {ControllerKind::kBaseline, ControllerKind::kSvocNoEstimator}) {
    const auto& w = W(Simulate("fig11_fault_a_0p1", kind), "fault");
    double worst = 0.0;
    for (int x = 1; x < 3; ++x) worst = std::max(worst, std::abs(w.p_mean_w[x] - 200.0) / 200.0);
    EXPECT_GT(worst, 0.25) << control::ControllerKindName(kind);
  }
  // The baseline loses power on the healthy phases on average (paper Fig. 7).
  const auto& base = W(Simulate("fig11_fault_a_0p1", ControllerKind::kBaseline), "fault");
  EXPECT_LT((base.p_mean_w[1] + base.p_mean_w[2]) / 2.0, 0.75 * 200.0);
}

// ---- recovery and frequency -------------------------------------------------------------------
TEST(PaperCases, AfterEachFaultClearsEveryPhaseRecoversWithin1sWithoutOvercurrent) {
  for (const char* name : {"fig11_fault_a_0p1", "fig12_fault_bc_0p1", "fig19_fault_a_0p1_hw",
                           "fig20_fault_bc_0p05_hw"}) {
    const auto& r = Simulate(name, ControllerKind::kSvoc);
    ASSERT_EQ(r.metrics.events.size(), 2u);
    const auto& clear = r.metrics.events[1];
    for (int x = 0; x < 3; ++x) {
      ASSERT_TRUE(clear.recovery_s[x].has_value()) << name << " phase " << kPh[x] << " never recovered";
      EXPECT_LE(*clear.recovery_s[x], 1.0) << name << " phase " << kPh[x];
      // One-cycle rms from one cycle after the clearing (a window straddling the clearing mixes the
      // fault current and the post-fault current at another phase angle: for a constant-amplitude
      // sinusoid with a phase step its one-cycle rms can exceed amplitude/sqrt2 by up to ~15 %), and
      // the instantaneous current from the clearing on, bounded by the peak of Imax.
      const double i_max = Cfg().cp.loop.i_max_rms_a;
      EXPECT_LE(W(r, "after_clear_1cyc").i_rms_max_a[x], i_max) << name << " phase " << kPh[x];
      EXPECT_LE(W(r, "after_clear").i_peak_max_a[x], std::sqrt(2.0) * i_max) << name << " phase " << kPh[x];
    }
  }
}

TEST(PaperCases, FrequencyStaysWithinHalfAHertzInEveryCase) {
  for (const char* name : {"fig09_power_step", "fig16_power_step_hw", "fig10_sag_a_10pct",
                           "fig17_sag_a_10pct_hw", "fig18_sag_bc_10pct_hw", "fig11_fault_a_0p1",
                           "fig12_fault_bc_0p1", "fig19_fault_a_0p1_hw", "fig20_fault_bc_0p05_hw"}) {
    const auto& m = Simulate(name, ControllerKind::kSvoc).metrics;
    EXPECT_GE(m.f_min_hz, 49.5) << name;
    EXPECT_LE(m.f_max_hz, 50.5) << name;
  }
}

}  // namespace
}  // namespace svoc::test
