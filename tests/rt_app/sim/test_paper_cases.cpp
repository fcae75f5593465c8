// Closed-loop acceptance on the paper's cases (label `integration`): controller + SUNDIALS plant in one
// process, lock-step at Ts, scenario files from scenarios/paper/. The thresholds live in each file's
// [acceptance] table, once; this test asserts the verdicts the run produced from them (and that the
// criteria it relies on are there), plus what no single scenario's table can say: comparisons between
// controllers and the consistency of the verdicts with the window metrics. Where the paper's claim
// does not reproduce, the tables say so (report_only) rather than bending (README, "Paper comparison").
#include <gtest/gtest.h>

#include <map>
#include <mutex>

#include "plant_hil/model/plant_config.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/sim/runner.hpp"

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

struct CaseRun {
  sim::Scenario sc;
  sim::RunResult r;
};

// Runs (once, cached) a paper scenario with a controller on the ARKODE plant.
const CaseRun& Simulate(const std::string& name, ControllerKind kind) {
  static std::map<std::pair<std::string, int>, CaseRun> cache;
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  const auto key = std::make_pair(name, static_cast<int>(kind));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  CaseRun& run = cache[key];
  run.sc = sim::LoadScenario(Root() + "/scenarios/paper/" + name + ".toml");
  sim::RunOptions opt;
  opt.controller = kind;
  opt.solver = plant::PlantSolverKind::kArkode;
  run.r = sim::RunScenario(run.sc, Cfg().cp, Cfg().pp, opt);
  EXPECT_TRUE(run.r.completed) << name;
  return run;
}

std::string Failures(const sim::RunResult& r) {
  std::string s;
  for (const auto& l : sim::FailureLines(r)) s += "\n  " + l;
  return s;
}

// The verdicts of one criterion (asserting it exists and was judged somewhere).
std::vector<sim::Verdict> Verdicts(const sim::RunResult& r, const std::string& criterion) {
  std::vector<sim::Verdict> out;
  for (const auto& v : r.verdicts)
    if (v.criterion == criterion) out.push_back(v);
  EXPECT_FALSE(out.empty()) << "no verdict of criterion " << criterion;
  return out;
}

// Every judged verdict of the S-VOC's run passed, and the criteria the figure is judged by exist.
void ExpectPasses(const std::string& name, const std::vector<std::string>& criteria,
                  ControllerKind kind = ControllerKind::kSvoc) {
  const sim::RunResult& r = Simulate(name, kind).r;
  EXPECT_TRUE(r.ok) << name << Failures(r);
  EXPECT_TRUE(r.trips.empty()) << name;
  for (const auto& c : criteria)
    for (const auto& v : Verdicts(r, c)) {
      EXPECT_TRUE(v.judged) << name << " " << c;
      EXPECT_TRUE(v.ok) << name << " " << sim::FailureLine(v);
    }
}

const sim::WindowMetrics& W(const sim::RunResult& r, const std::string& name) {
  const auto* w = r.metrics.Window(name);
  if (!w) throw std::runtime_error("no window " + name);
  return *w;
}

// ---- the figures -------------------------------------------------------------------------------
TEST(PaperCases, PowerStep600To900WSettlesWithin300msWithoutOvershoot) {
  ExpectPasses("fig09_power_step", {"settling", "overshoot", "final_value", "frequency"});
}

TEST(PaperCases, PowerStep300To900WWithRlLoadSettlesWithin300ms) {
  ExpectPasses("fig16_power_step_hw", {"settling", "overshoot", "final_value", "frequency"});
}

TEST(PaperCases, TenPercentSagOnPhaseAGetsReactiveSupportHealthyPhasesUnaffected) {
  for (const char* n : {"fig10_sag_a_10pct", "fig17_sag_a_10pct_hw"})
    ExpectPasses(n, {"sagged_q_support", "healthy_q_unaffected", "healthy_p_unaffected", "frequency"});
}

TEST(PaperCases, TenPercentSagOnPhasesBAndCGetsReactiveSupportPhaseAUnaffected) {
  ExpectPasses("fig18_sag_bc_10pct_hw", {"sagged_q_support", "healthy_q_unaffected", "healthy_p_unaffected", "frequency"});
}

const std::vector<std::string> kFaultCriteria{"current_run", "faulty_current_limited", "faulty_q_injection",
                                              "healthy_p_held", "frequency"};
const std::vector<std::string> kRecoveryCriteria{"recovery", "current_after_clear", "peak_after_clear"};

TEST(PaperCases, PhaseAAtTenthPuLimitedReactiveAndHealthyPhasesHoldPower) {
  ExpectPasses("fig11_fault_a_0p1", kFaultCriteria);
  ExpectPasses("fig19_fault_a_0p1_hw", kFaultCriteria);
}

TEST(PaperCases, PhasesBAndCAtTenthPuLimitedReactiveAndPhaseAHoldsPower) {
  ExpectPasses("fig12_fault_bc_0p1", kFaultCriteria);
}

TEST(PaperCases, PhasesBAndCAtFivePercentLimitedReactiveAndPhaseAHoldsPower) {
  ExpectPasses("fig20_fault_bc_0p05_hw", kFaultCriteria);
}

TEST(PaperCases, AfterEachFaultClearsEveryPhaseRecoversWithin1sWithoutOvercurrent) {
  for (const char* n : {"fig11_fault_a_0p1", "fig12_fault_bc_0p1", "fig19_fault_a_0p1_hw", "fig20_fault_bc_0p05_hw"})
    ExpectPasses(n, kRecoveryCriteria);
}

TEST(PaperCases, TheSvocVariantsPassTheFaultCriteriaOfTheExistingVocCase) {
  ExpectPasses("fig07_existing_voc_fault_a", kFaultCriteria);
}

// ---- the comparison the paper makes (Fig. 7 vs Fig. 11) -------------------------------------------
TEST(PaperCases, WithoutTheEstimatorHealthyPhasesDeviateMoreThan25PercentInTheOnePhaseFault) {
  // Per run (the criteria in fig11's table): the baseline and svoc-noest deviate by > 25 %, the
  // baseline loses > 25 %. Measured: svoc-noest OVER-delivers (~+29 %), so the paper's "lose" is
  // reported for it, not judged.
  for (auto kind : {ControllerKind::kBaseline, ControllerKind::kSvocNoEstimator}) {
    const sim::RunResult& r = Simulate("fig11_fault_a_0p1", kind).r;
    for (const auto& v : Verdicts(r, "healthy_deviate_without_estimator")) EXPECT_TRUE(v.ok) << sim::FailureLine(v);
  }
  for (const auto& v : Verdicts(Simulate("fig11_fault_a_0p1", ControllerKind::kBaseline).r, "healthy_lose_power"))
    EXPECT_TRUE(v.ok) << sim::FailureLine(v);
  for (const auto& v : Verdicts(Simulate("fig11_fault_a_0p1", ControllerKind::kSvocNoEstimator).r, "healthy_lose_power_noest"))
    EXPECT_FALSE(v.judged);
  // Across runs (no single table can say it): the estimator is what holds the healthy phases. The
  // S-VOC's worst healthy-phase one-cycle deviation is below both others' window-mean deviation.
  double svoc_worst = 0.0;
  for (const auto& v : Verdicts(Simulate("fig11_fault_a_0p1", ControllerKind::kSvoc).r, "healthy_p_held"))
    svoc_worst = std::max(svoc_worst, v.value);
  for (auto kind : {ControllerKind::kBaseline, ControllerKind::kSvocNoEstimator}) {
    const auto v = Verdicts(Simulate("fig11_fault_a_0p1", kind).r, "healthy_deviate_without_estimator");
    ASSERT_EQ(v.size(), 1u);
    EXPECT_LT(svoc_worst, v[0].value) << control::ControllerKindName(kind);
  }
}

TEST(PaperCases, TheExistingVocLosesHealthyPowerAndSupportsTheFaultyPhase) {
  // Fig. 7's claims for the existing VOC, judged in its table (its current limit is judged there too
  // and reported; README, "Paper comparison").
  const sim::RunResult& r = Simulate("fig07_existing_voc_fault_a", ControllerKind::kBaseline).r;
  for (const auto& v : Verdicts(r, "claim_healthy_lose_power")) EXPECT_TRUE(v.ok) << sim::FailureLine(v);
  for (const auto& v : Verdicts(r, "claim_q_support")) EXPECT_TRUE(v.ok) << sim::FailureLine(v);
  EXPECT_FALSE(Verdicts(r, "claim_current_limited").empty());
}

// ---- the verdicts agree with the window metrics of the same run --------------------------------
TEST(PaperCases, VerdictsAgreeWithTheWindowMetricsOfTheSameRun) {
  const sim::RunResult& step = Simulate("fig09_power_step", ControllerKind::kSvoc).r;
  const auto fv = Verdicts(step, "final_value");
  ASSERT_EQ(fv.size(), 3u);
  for (int x = 0; x < 3; ++x) {
    const double p_ref = step.metrics.events[0].p_ref_w[x];  // the P* of the step
    EXPECT_NEAR(fv[static_cast<std::size_t>(x)].value, 100.0 * std::abs(W(step, "after").p_mean_w[x] - p_ref) / p_ref, 1e-9);
  }
  const sim::RunResult& f = Simulate("fig11_fault_a_0p1", ControllerKind::kSvoc).r;
  const auto lim = Verdicts(f, "faulty_current_limited");
  ASSERT_EQ(lim.size(), 1u);
  EXPECT_DOUBLE_EQ(lim[0].value, W(f, "fault_3cyc").i_rms_max_a[0]);
  const auto rec = Verdicts(f, "recovery");
  ASSERT_EQ(rec.size(), 3u);
  for (int x = 0; x < 3; ++x) EXPECT_DOUBLE_EQ(rec[static_cast<std::size_t>(x)].value, *f.metrics.events[1].recovery_s[x]);
}

}  // namespace
}  // namespace svoc::test
