// Acceptance criteria (scenario/acceptance.hpp) and their verdicts (sim/verdicts.hpp) on synthetic
// sinusoids whose one-cycle values are known in closed form, plus every documented load error.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <regex>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/sim/metrics.hpp"
#include "rt_app/sim/verdicts.hpp"
#include "tests/support/scenario_test_util.hpp"

namespace svoc::test {
namespace {

constexpr double kTs = 50e-6, kFn = 50.0, kVn = 50.0, kPi = 3.14159265358979323846;
constexpr double kImax = 10.0, kSrated = 1000.0;

// A scenario: 2 s, P* = 600 W, one fault on `fault_phases` from 0.5 s to 1.5 s, windows pre / fault,
// and the given [acceptance] text.
std::string ScenarioText(const std::string& acceptance, const std::string& fault_phases = "a") {
  return "name = \"t\"\nduration_s = 2.0\n[initial]\np_total_w = 600.0\n"
         "[[grid]]\nt_s = 0.5\nphases = \"" + fault_phases + "\"\nresidual_pu = 0.5\n"
         "[[grid]]\nt_s = 1.5\nphases = \"" + fault_phases + "\"\nclear = true\n"
         "[[window]]\nname = \"pre\"\nt0_s = 0.3\nt1_s = 0.5\n"
         "[[window]]\nname = \"fault\"\nt0_s = 0.6\nt1_s = 1.5\n" + acceptance;
}

// Feeds 2 s of samples: phase x voltage amplitude v_pk(t, x), current amplitude i_pk(t, x) at angle
// -phi(t, x) behind the voltage (generator convention: phi > 0 lags, delivering Q > 0).
struct Signals {
  std::function<double(double, int)> v_rms = [](double, int) { return kVn; };
  std::function<double(double, int)> i_rms = [](double, int) { return 4.0; };
  std::function<double(double, int)> phi = [](double, int) { return 0.0; };
  control::Abc p_ref{200, 200, 200}, q_ref{0, 0, 0};
};

void Feed(sim::MetricsAccumulator& acc, const Signals& s) {
  const auto n = static_cast<std::size_t>(std::llround(2.0 / kTs));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * kTs;
    sim::MetricsSample m;
    m.t_s = t;
    for (int x = 0; x < 3; ++x) {
      const double th = 2 * kPi * kFn * t - 2 * kPi / 3 * x;
      m.v_pcc_v[x] = std::sqrt(2.0) * s.v_rms(t, x) * std::cos(th);
      m.i_inv_a[x] = std::sqrt(2.0) * s.i_rms(t, x) * std::cos(th - s.phi(t, x));
    }
    m.f_hz = kFn;
    m.f_grid_hz = kFn;
    m.p_ref_w = s.p_ref;
    m.q_ref_var = s.q_ref;
    acc.Add(m);
  }
}

std::vector<sim::Verdict> JudgeSignals(const sim::Scenario& sc, const Signals& s, std::vector<sim::TripRecord> trips = {},
                              const std::string& controller = "svoc") {
  sim::MetricsAccumulator acc(sc, kTs, kFn, kVn);
  Feed(acc, s);
  return sim::Judge(acc, {controller, kImax, kSrated, std::move(trips)});
}

const sim::Verdict& Find(const std::vector<sim::Verdict>& vs, const std::string& criterion, const std::string& phase) {
  for (const auto& v : vs)
    if (v.criterion == criterion && v.phase == phase) return v;
  throw std::runtime_error("no verdict " + criterion + " phase " + phase);
}

std::string Error(const std::string& text) { return ScenarioError(text); }

TEST(Acceptance, EveryCycleCatchesAOneCycleExcursionThatTheWindowMeanHides) {
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(R"(
[acceptance.each]
check = "p_band"
window = "fault"
phases = "b"
band_pct = 5.0
[acceptance.mean]
check = "p_band"
window = "fault"
phases = "b"
statistic = "mean"
band_pct = 5.0
)"), "s.toml");
  Signals s;  // 50 V x 4 A = 200 W per phase; phase b's current doubled for one cycle at 1.0 s
  s.i_rms = [](double t, int x) { return x == 1 && t >= 1.0 && t < 1.02 ? 8.0 : 4.0; };
  const auto vs = JudgeSignals(sc, s);
  const auto& each = Find(vs, "each", "b");
  const auto& mean = Find(vs, "mean", "b");
  // The one-cycle P reaches 400 W (100 % above P*) one cycle after the step.
  EXPECT_FALSE(each.ok);
  EXPECT_NEAR(each.value, 100.0, 0.5);
  EXPECT_NEAR(each.t_worst_s, 1.02, 1e-3);
  // Over the 0.9 s window the extra 200 W for one cycle shifts the mean by 200 * 0.02 / 0.9 = 4.4 W = 2.2 %.
  EXPECT_TRUE(mean.ok);
  EXPECT_NEAR(mean.value, 200.0 * 0.02 / 0.9 / 200.0 * 100.0, 0.05);
  EXPECT_FALSE(sim::RunOk(true, vs));
}

TEST(Acceptance, CurrentLimitsAreJudgedInAmpsScaledFromImax) {
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(R"(
[acceptance.limit]
check = "i_rms_max"
window = "fault"
phases = "a"
limit_imax = 1.05
[acceptance.tight]
check = "i_rms_max"
window = "fault"
phases = "a"
limit_imax = 1.0
[acceptance.peak]
check = "i_peak_max"
window = "fault"
phases = "a"
limit_imax_peak = 1.0
)"), "s.toml");
  Signals s;
  s.i_rms = [](double, int x) { return x == 0 ? 10.4 : 4.0; };
  const auto vs = JudgeSignals(sc, s);
  EXPECT_NEAR(Find(vs, "limit", "a").value, 10.4, 1e-6);
  EXPECT_DOUBLE_EQ(Find(vs, "limit", "a").limit, 10.5);
  EXPECT_TRUE(Find(vs, "limit", "a").ok);
  EXPECT_FALSE(Find(vs, "tight", "a").ok);
  EXPECT_NEAR(Find(vs, "peak", "a").value, 10.4 * std::sqrt(2.0), 1e-3);  // sampled peak of the sinusoid
  EXPECT_FALSE(Find(vs, "peak", "a").ok);                                 // 14.7 A > sqrt2 * 10 A
}

TEST(Acceptance, QBandIsJudgedOnlyWhileThePccVoltageIsInItsBand) {
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(R"(
[acceptance.q_in_band]
check = "q_band"
during = "run"
band_var = 10.0
v_within_pct = 5.0
[acceptance.q_always]
check = "q_band"
during = "run"
band_var = 10.0
)"), "s.toml");
  // Phase a sags to 0.8 pu over [0.9, 1.2) s and delivers 30 var one cycle inside that, [0.92, 1.18) s,
  // so every one-cycle Q above 0 falls in the sag.
  Signals s;
  auto q_on = [](double t, int x) { return x == 0 && t >= 0.92 && t < 1.18; };
  s.v_rms = [](double t, int x) { return x == 0 && t >= 0.9 && t < 1.2 ? 40.0 : kVn; };
  s.i_rms = [=](double t, int x) {
    return q_on(t, x) ? std::hypot(160.0, 30.0) / 40.0 : 4.0;
  };
  s.phi = [=](double t, int x) { return q_on(t, x) ? std::atan2(30.0, 160.0) : 0.0; };
  const auto vs = JudgeSignals(sc, s);
  EXPECT_TRUE(Find(vs, "q_in_band", "a").ok) << Find(vs, "q_in_band", "a").value;
  EXPECT_LT(Find(vs, "q_in_band", "a").n, Find(vs, "q_always", "a").n);
  EXPECT_FALSE(Find(vs, "q_always", "a").ok);
  EXPECT_NEAR(Find(vs, "q_always", "a").value, 30.0, 1.0);
  EXPECT_NEAR(Find(vs, "q_always", "b").value, 0.0, 1e-6);
}

TEST(Acceptance, RecoveryIsTheTimeFromTheEventAfterWhichPStaysInTheBand) {
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(R"(
[acceptance.recovery]
check = "recovery"
during = "clear"
band_pct = 5.0
max_s = 0.2
)"), "s.toml");
  Signals s;  // phase a delivers 100 W until 1.8 s (0.3 s after the clearing), then 200 W
  s.i_rms = [](double t, int x) { return x == 0 && t < 1.8 ? 2.0 : 4.0; };
  const auto vs = JudgeSignals(sc, s);
  // The one-cycle P enters the +-5 % band 0.95 cycle after 1.8 s: recovery 0.3 + 0.019 s.
  EXPECT_NEAR(Find(vs, "recovery", "a").value, 0.319, 0.002);
  EXPECT_FALSE(Find(vs, "recovery", "a").ok);
  EXPECT_DOUBLE_EQ(Find(vs, "recovery", "b").value, 0.0);
  EXPECT_TRUE(Find(vs, "recovery", "b").ok);
}

TEST(Acceptance, FaultyAndHealthyAreThePhasesUnderAFaultAtTheWindowStart) {
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(R"(
[acceptance.healthy]
check = "p_band"
during = "fault"
from_s = 0.1
phases = "healthy"
band_pct = 5.0
[acceptance.faulty]
check = "i_rms_max"
during = "fault"
from_s = 0.06
phases = "faulty"
limit_a = 100.0
)", "bc"), "s.toml");
  const auto healthy = sim::ResolveWindows(sc.acceptance[0], sc);
  ASSERT_EQ(healthy.size(), 1u);
  EXPECT_EQ(healthy[0].label, "fault#1");
  EXPECT_DOUBLE_EQ(healthy[0].t0_s, 0.6);
  EXPECT_DOUBLE_EQ(healthy[0].t1_s, 1.5);
  EXPECT_TRUE(healthy[0].phases[0] && !healthy[0].phases[1] && !healthy[0].phases[2]);
  const auto faulty = sim::ResolveWindows(sc.acceptance[1], sc);
  ASSERT_EQ(faulty.size(), 1u);
  EXPECT_DOUBLE_EQ(faulty[0].t0_s, 0.56);
  EXPECT_TRUE(!faulty[0].phases[0] && faulty[0].phases[1] && faulty[0].phases[2]);
}

TEST(Acceptance, PhaseJumpConditionsSelectTheFaultsTheyApplyTo) {
  const std::string acc = R"(
[acceptance.small]
check = "p_band"
during = "fault"
phases = "healthy"
band_pct = 5.0
jump_below_deg = 30.0
[acceptance.large]
check = "p_band"
during = "fault"
phases = "healthy"
band_pct = 10.0
jump_at_least_deg = 30.0
)";
  std::string text = ScenarioText(acc);
  text.replace(text.find("residual_pu = 0.5"), 17, "residual_pu = 0.5\nphase_jump_deg = -30.0");
  const sim::Scenario sc = sim::ParseScenario(text, "s.toml");
  EXPECT_TRUE(sim::ResolveWindows(sc.acceptance[0], sc).empty());
  EXPECT_EQ(sim::ResolveWindows(sc.acceptance[1], sc).size(), 1u);
}

TEST(Acceptance, AnUnexpectedTripFailsTheRunAndAnExpectedOnePasses) {
  const sim::TripRecord trip{"overcurrent", 1, 0.7, 14000, 22.0, 21.2, "overcurrent trip: ..."};
  const sim::Scenario none = sim::ParseScenario(ScenarioText(""), "s.toml");
  auto vs = JudgeSignals(none, Signals{}, {trip});
  ASSERT_EQ(vs.size(), 1u);
  EXPECT_EQ(vs[0].criterion, "no_trip");
  EXPECT_FALSE(vs[0].ok);
  EXPECT_DOUBLE_EQ(vs[0].value, 0.7);
  EXPECT_FALSE(sim::RunOk(true, vs));
  EXPECT_TRUE(sim::RunOk(true, JudgeSignals(none, Signals{}, {})));
  EXPECT_FALSE(sim::RunOk(false, JudgeSignals(none, Signals{}, {})));  // a run that did not complete is never ok
  const sim::Scenario expected = sim::ParseScenario(ScenarioText(R"(
[acceptance.trips]
check = "trip"
expect = "overcurrent"
)"), "s.toml");
  EXPECT_TRUE(sim::RunOk(true, JudgeSignals(expected, Signals{}, {trip})));
  EXPECT_FALSE(sim::RunOk(true, JudgeSignals(expected, Signals{}, {})));  // expected, but it did not trip
  const sim::Scenario other = sim::ParseScenario(ScenarioText(R"(
[acceptance.trips]
check = "trip"
expect = "loss of synchronism"
)"), "s.toml");
  EXPECT_FALSE(sim::RunOk(true, JudgeSignals(other, Signals{}, {trip})));
}

TEST(Acceptance, ReportOnlyAndOtherControllersCriteriaNeverFailTheRun) {
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(R"(
[acceptance.info]
check = "i_rms_max"
during = "run"
limit_a = 0.1
report_only = true
[acceptance.baseline_only]
check = "i_rms_max"
during = "run"
limit_a = 0.1
controllers = ["baseline"]
)"), "s.toml");
  const auto vs = JudgeSignals(sc, Signals{});
  EXPECT_TRUE(sim::RunOk(true, vs));
  EXPECT_FALSE(Find(vs, "info", "a").ok);
  EXPECT_FALSE(Find(vs, "info", "a").judged);
  for (const auto& v : vs) EXPECT_NE(v.criterion, "baseline_only");
  EXPECT_FALSE(sim::RunOk(true, JudgeSignals(sc, Signals{}, {}, "baseline")));
}

TEST(Acceptance, SequencePhasorsOfAKnownUnbalancedSet) {
  // From 0.5 s: V = V+ (45 V) + V- (10 V at 30 deg); I = I+ lagging V+ by 90 deg (3 A, delivering Q)
  // + I- leading V- by 90 deg (2 A). Before: balanced 50 V, 4 A in phase.
  const sim::Scenario sc = sim::ParseScenario(ScenarioText(""), "s.toml");
  sim::MetricsAccumulator acc(sc, kTs, kFn, kVn);
  const auto n = static_cast<std::size_t>(std::llround(2.0 / kTs));
  using C = std::complex<double>;
  const C a = std::polar(1.0, 2 * kPi / 3);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * kTs;
    const C rot = std::polar(1.0, 2 * kPi * kFn * t);
    const bool on = t >= 0.5 && t < 1.5;
    const C vp = on ? C(45.0) : C(50.0), vn = on ? std::polar(10.0, kPi / 6) : C(0.0);
    const C ip = on ? C(0.0, -3.0) : C(4.0), in = on ? vn / std::abs(vn) * C(0.0, 2.0) : C(0.0);
    sim::MetricsSample m;
    m.t_s = t;
    for (int x = 0; x < 3; ++x) {
      const C ap = std::pow(a, -x), an = std::pow(a, x);  // a-b-c order: b lags a by 120 deg
      m.v_pcc_v[x] = std::sqrt(2.0) * std::real((vp * ap + vn * an) * rot);
      m.i_inv_a[x] = std::sqrt(2.0) * std::real((ip * ap + in * an) * rot);
    }
    m.f_hz = m.f_grid_hz = kFn;
    acc.Add(m);
  }
  const sim::RunMetrics rm = acc.Finish();
  ASSERT_TRUE(rm.events[0].sequence.has_value());
  const sim::SequenceMetrics& s = *rm.events[0].sequence;
  EXPECT_NEAR(s.v_pos_pu, 0.9, 1e-6);
  EXPECT_NEAR(s.v_neg_pu, 0.2, 1e-6);
  EXPECT_NEAR(s.v_pos_pre_pu, 1.0, 1e-6);
  EXPECT_NEAR(s.i_pos_a, 3.0, 1e-6);
  EXPECT_NEAR(s.iq_pos_a, 3.0, 1e-6);
  EXPECT_NEAR(s.id_pos_a, 0.0, 1e-6);
  EXPECT_NEAR(s.iq_pos_pre_a, 0.0, 1e-6);
  EXPECT_NEAR(s.i_neg_a, 2.0, 1e-6);
  ASSERT_TRUE(s.i_neg_angle_deg.has_value());
  EXPECT_NEAR(*s.i_neg_angle_deg, 90.0, 1e-6);
  // A one-cycle DFT reaches 90 % of a step within one cycle of it (its window straddles the step
  // until then; the 100 Hz term of a partly filled window makes it 0.6..0.9 cycle).
  ASSERT_TRUE(s.i_neg_response_s.has_value());
  EXPECT_GT(*s.i_neg_response_s, 0.010);
  EXPECT_LE(*s.i_neg_response_s, 0.020);
  ASSERT_TRUE(s.iq_response_s.has_value());
  EXPECT_GT(*s.iq_response_s, 0.010);
  EXPECT_LE(*s.iq_response_s, 0.020);
}

TEST(Acceptance, ErrorsNameFileLineKeyAndTheAllowedRange) {
  struct Case {
    std::string acceptance, expect;
  };
  const std::vector<Case> cases{
      {"[acceptance.x]\ncheck = \"i_rms_max\"\nduring = \"run\"\nlimit_a = 5.0\ncolour = 1\n",
       "acceptance.x.colour: unknown key"},
      {"[acceptance.x]\ncheck = \"i_rms_mux\"\nduring = \"run\"\n", "acceptance.x.check: \"i_rms_mux\" is not a check"},
      {"[acceptance.x]\ncheck = \"p_band\"\nduring = \"run\"\nband_pct = 5000.0\n",
       "acceptance.x.band_pct: 5000.0 is out of range [1e-06, 1000] % of |P*|"},
      {"[acceptance.x]\ncheck = \"p_band\"\nduring = \"run\"\nband_pct = 5.0\nband_w = 5.0\n", "give band_pct or band_w, not both"},
      {"[acceptance.x]\ncheck = \"p_band\"\nduring = \"run\"\n", "missing: give band_pct or band_w"},
      {"[acceptance.x]\ncheck = \"p_band\"\nwindow = \"nowhere\"\nband_pct = 5.0\n",
       "acceptance.x: window \"nowhere\" is not a [[window]] of s.toml"},
      {"[acceptance.x]\ncheck = \"p_band\"\nband_pct = 5.0\n", "acceptance.x.during: missing"},
      {"[acceptance.x]\ncheck = \"p_band\"\nduring = \"setpoint\"\nband_pct = 5.0\n",
       "acceptance.x: the scenario has no setpoint event"},
      {"[acceptance.x]\ncheck = \"p_band\"\nduring = \"fault\"\nfrom_s = 1.2\nband_pct = 5.0\n",
       "window fault#1 [1.700000, 1.500000) s is empty"},
      {"[acceptance.x]\ncheck = \"trip\"\nexpect = \"boom\"\n", "acceptance.x.expect: \"boom\" is not a trip cause"},
      {"[acceptance.x]\ncheck = \"trip\"\nfamilies = [\"fault\"]\n", "only in test matrix files"},
      {"[acceptance.x]\ncheck = \"q_band\"\nduring = \"run\"\nband_var = 10.0\nphases = \"abd\"\n",
       "acceptance.x.phases: \"abd\" is not a phase set"},
      {"[acceptance.x]\ncheck = \"i_rms_max\"\nduring = \"run\"\nlimit_a = 5.0\nstatistic = \"mean\"\n",
       "statistic: only for p_band and q_band"},
      {"[acceptance.\"bad name\"]\ncheck = \"trip\"\n", "criterion names are 1-48 characters"},
      {"[acceptance.x]\ncheck = \"overshoot\"\nduring = \"run\"\nmax_pct = 25.0\n", "overshoot needs during = \"setpoint\""},
      {"[acceptance.x]\ncheck = \"q_change\"\nwindow = \"fault\"\nreference = \"before\"\nmin_var = 100.0\n",
       "reference \"before\" is not a [[window]]"},
      {"[acceptance.x]\ncheck = \"i_rms_max\"\nduring = \"run\"\nlimit_imax = 1.0\ncontrollers = [\"svoc2\"]\n",
       "acceptance.x.controllers: element 0 = \"svoc2\" is not allowed"},
  };
  for (const auto& c : cases) {
    const std::string e = Error(ScenarioText(c.acceptance));
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.acceptance << " -> " << e;
    EXPECT_TRUE(std::regex_search(e, std::regex("^s\\.toml:[0-9]+:[0-9]+: "))) << "names file:line:col: " << e;
  }
}

}  // namespace
}  // namespace svoc::test
