// Microgrid scenario files ([microgrid], [[breaker]], [[load_step]]), the synchronism check, the
// per-rating controller and the N-branch scenario plant (scenarios/README.md "Microgrid").
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>

#include "plant_hil/playback/microgrid_player.hpp"
#include "plant_hil/playback/sync_check.hpp"
#include "tests/support/microgrid_test_util.hpp"
#include "tests/support/scenario_test_util.hpp"

namespace svoc {
namespace {

const char* kBase = R"(
name = "mg"
duration_s = 2.0
[initial]
p_total_w = 0.0
)";

std::string With(const std::string& extra) { return std::string(kBase) + extra; }

TEST(MicrogridScenario, ParsesInvertersLoadBanksBreakerAndLoadStepEvents) {
  const sim::Scenario sc = sim::ParseScenario(With(R"(
[microgrid]
breaker_closed = true
bus_c_f = 5e-6
[[microgrid.inverter]]
rating_va = 1000.0
[[microgrid.inverter]]
rating_va = 500.0
line_r_ohm = 0.1
line_l_h = 1e-3
start_s = 0.8
p_total_w = 150.0
[[microgrid.load]]
load_b = { r_ohm = 12.5, l_h = 2e-3 }
[microgrid.sync_check]
max_df_hz = 0.2
[[breaker]]
t_s = 1.5
action = "reconnect"
resync = false
timeout_s = 0.3
expect = "refused"
[[breaker]]
t_s = 0.5
action = "open"
interrupt = "forced"
[[load_step]]
t_s = 1.0
bank = 2
load_a = { r_ohm = 25.0, l_h = 2e-3 }
load_b = { enabled = false }
)"), "s.toml");
  const sim::MicrogridSpec& mg = sc.microgrid;
  ASSERT_TRUE(mg.present);
  ASSERT_EQ(mg.inverters.size(), 2u);
  EXPECT_EQ(mg.inverters[1].rating_va, 500.0);
  EXPECT_EQ(mg.inverters[1].line_l_h, 1e-3);
  EXPECT_EQ(mg.inverters[1].start_s, 0.8);
  ASSERT_TRUE(mg.inverters[1].initial.has_value());
  EXPECT_DOUBLE_EQ(mg.inverters[1].initial->p_w[0], 50.0);
  EXPECT_FALSE(mg.inverters[0].initial.has_value());
  ASSERT_EQ(mg.extra_loads.size(), 1u);
  EXPECT_FALSE(mg.extra_loads[0][0].enabled);
  EXPECT_TRUE(mg.extra_loads[0][1].enabled);
  EXPECT_EQ(mg.sync.max_df_hz, 0.2);
  EXPECT_EQ(mg.sync.max_dphi_deg, 10.0);  // the ANSI 25 defaults of the README
  ASSERT_EQ(mg.breaker.size(), 2u);
  EXPECT_EQ(mg.breaker[0].action, sim::BreakerAction::kOpen);  // time-sorted
  EXPECT_TRUE(mg.breaker[0].forced);
  EXPECT_EQ(mg.breaker[1].action, sim::BreakerAction::kReconnect);
  EXPECT_FALSE(mg.breaker[1].resync);
  EXPECT_FALSE(mg.breaker[1].expect_closed);
  ASSERT_EQ(mg.load_steps.size(), 1u);
  EXPECT_EQ(mg.load_steps[0].bank, 1);
  EXPECT_TRUE(mg.load_steps[0].phase[0].has_value());
  EXPECT_FALSE(mg.load_steps[0].phase[1]->enabled);
  EXPECT_FALSE(mg.load_steps[0].phase[2].has_value());
}

TEST(MicrogridScenario, AScenarioWithoutMicrogridIsTheSingleInverterAsBefore) {
  EXPECT_FALSE(sim::ParseScenario(kBase, "s.toml").microgrid.present);
}

struct BadCase {
  const char* extra;
  const char* expect;  // substrings of the message, '|'-separated
};

TEST(MicrogridScenario, BadInputNamesTheFieldAndTheAllowedRange) {
  const BadCase cases[] = {
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 5.0\n", "microgrid.inverter[0].rating_va|10"},
      {"[microgrid]\n", "microgrid.inverter"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\nline_r_ohm = 0.1\n", "line_l_h|line_r_ohm > 0"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\nline_l_h = 1e-3\n", "bus_c_f|> 0"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\nratng = 2\n", "ratng"},
      {"[[breaker]]\nt_s = 1.0\naction = \"open\"\n", "breaker|needs a [microgrid]"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[[breaker]]\nt_s = 1.0\naction = \"trip\"\n",
       "breaker[0].action|open"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[[breaker]]\nt_s = 3.0\naction = \"open\"\n",
       "breaker[0].t_s|duration_s"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[[load_step]]\nt_s = 1.0\nbank = 2\nload_a = { r_ohm = 25.0, l_h = 2e-3 }\n",
       "load_step[0].bank|1"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[[load_step]]\nt_s = 1.0\nload_a = { r_ohm = 2.0, l_h = 2e-3 }\n",
       "r_ohm|5"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[[load_step]]\nt_s = 1.0\n", "load_step[0]|changes nothing"},
      {"[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[microgrid.sync_check]\nmax_dphi_deg = 120.0\n",
       "max_dphi_deg|90"},
  };
  for (const BadCase& c : cases) {
    const std::string err = test::ScenarioError(With(c.extra));
    ASSERT_FALSE(err.empty()) << c.extra;
    std::string want = c.expect;
    std::size_t a = 0;
    while (a <= want.size()) {
      const std::size_t b = std::min(want.find('|', a), want.size());
      EXPECT_NE(err.find(want.substr(a, b - a)), std::string::npos) << err << "\n  wanted: " << want.substr(a, b - a);
      a = b + 1;
    }
  }
  // Five inverters: more than the plant's four branches.
  std::string five = "[microgrid]\n";
  for (int k = 0; k < 5; ++k) five += "[[microgrid.inverter]]\nrating_va = 1e3\n";
  EXPECT_NE(test::ScenarioError(With(five)).find("1..4 inverters"), std::string::npos);
}

TEST(MicrogridScenario, ASetpointBeyondAnInvertersOwnRatingIsRefusedNamingItsRating) {
  const sim::Scenario sc = sim::ParseScenario(With(R"(
[microgrid]
[[microgrid.inverter]]
rating_va = 1000.0
[[microgrid.inverter]]
rating_va = 300.0
[[setpoint]]
t_s = 1.0
p_total_w = 600.0
)"), "s.toml");
  try {
    sim::CheckScenarioFits(sc, test::ShippedConfig().cp);
    FAIL() << "a 600 W setpoint fits a 300 VA inverter";
  } catch (const config::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("microgrid.inverter[1].rating_va"), std::string::npos) << m;
    EXPECT_NE(m.find("inverter 2"), std::string::npos) << m;
  }
}

TEST(MicrogridScenario, EveryShippedMicrogridScenarioLoadsAndFitsItsRatings) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(SVOC_SOURCE_DIR) + "/scenarios/microgrid")) {
    if (e.path().extension() != ".toml") continue;
    const sim::Scenario sc = sim::LoadScenario(e.path().string(), test::ShippedConfig().cp);
    EXPECT_TRUE(sc.microgrid.present) << e.path();
    EXPECT_NO_THROW(sim::MicrogridNetwork(sc, test::ShippedConfig().pc)) << e.path();
    ++n;
  }
  EXPECT_GE(n, 7);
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
    control::Abc vb{}, vg{};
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

TEST(ControllerForRating, ScalesRatingDroopGainsLimitAndTripWithTheRatingOnly) {
  const control::ControllerParams& cp = test::ShippedConfig().cp;
  const control::ControllerParams h = sim::ControllerForRating(cp, 500.0);
  EXPECT_EQ(h.s_rated_va, 500.0);
  EXPECT_DOUBLE_EQ(h.loop.i_max_rms_a, cp.loop.i_max_rms_a / 2.0);
  EXPECT_DOUBLE_EQ(h.protection.oc_trip_a, cp.protection.oc_trip_a / 2.0);
  // The same droop in % of its own rating: K = k_v k_i / C doubles for half the rating.
  EXPECT_NEAR(h.osc.k_v * h.osc.k_i / h.osc.c_f, 2.0 * cp.osc.k_v * cp.osc.k_i / cp.osc.c_f, 1e-9);
  EXPECT_EQ(h.loop.kp_v, cp.loop.kp_v);
  EXPECT_EQ(h.loop.ki_v, cp.loop.ki_v);
  const control::ControllerParams same = sim::ControllerForRating(cp, cp.s_rated_va);
  EXPECT_EQ(same.osc.c_f, cp.osc.c_f);
  EXPECT_EQ(same.osc.xi, cp.osc.xi);
}

TEST(ControllerForRating, GivesTheIslandsVirtualInductanceInPerUnitOfTheRating) {
  const control::ControllerParams& cp = test::ShippedConfig().cp;
  // The same 0.19 pu reactance for every inverter: twice the inductance at half the rating.
  EXPECT_DOUBLE_EQ(sim::ControllerForRating(cp, 500.0).island.virtual_l_h, 2.0 * cp.island.virtual_l_h);
  EXPECT_EQ(sim::ControllerForRating(cp, cp.s_rated_va).island.virtual_l_h, cp.island.virtual_l_h);
}

TEST(MicrogridScenario, ReadsEachInvertersLineDropCompensationAndChecksItsRange) {
  const sim::Scenario sc = sim::ParseScenario(With(R"(
[microgrid]
bus_c_f = 1e-6
[[microgrid.inverter]]
rating_va = 1000.0
line_r_ohm = 0.1
line_l_h = 1e-3
ldc_r_ohm = 0.09
ldc_l_h = 1.1e-3
[[microgrid.inverter]]
rating_va = 1000.0
[[microgrid.inverter]]
rating_va = 1000.0
line_r_ohm = 0.2
line_l_h = 2e-3
[[microgrid.inverter]]
rating_va = 1000.0
line_r_ohm = 0.2
line_l_h = 2e-3
ldc_r_ohm = 0.0
ldc_l_h = 0.0
)"), "s.toml");
  ASSERT_EQ(sc.microgrid.inverters.size(), 4u);
  EXPECT_EQ(*sc.microgrid.inverters[0].ldc_r_ohm, 0.09);
  EXPECT_EQ(*sc.microgrid.inverters[0].ldc_l_h, 1.1e-3);
  EXPECT_FALSE(sc.microgrid.inverters[1].ldc_r_ohm.has_value());  // no feeder: [controller.island]
  EXPECT_EQ(*sc.microgrid.inverters[2].ldc_r_ohm, 0.2);  // not given: commissioned to its feeder
  EXPECT_EQ(*sc.microgrid.inverters[2].ldc_l_h, 2e-3);
  EXPECT_EQ(*sc.microgrid.inverters[3].ldc_r_ohm, 0.0);  // explicitly off
  EXPECT_EQ(*sc.microgrid.inverters[3].ldc_l_h, 0.0);
  const std::string err = test::ScenarioError(With("[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\nldc_l_h = 0.5\n"));
  EXPECT_NE(err.find("ldc_l_h"), std::string::npos) << err;
  EXPECT_NE(err.find("0.5"), std::string::npos) << err;
}

TEST(MicrogridScenario, BusLevelCriteriaParseAndAreRefusedOutsideAMicrogridOrWithBadKeys) {
  const std::string mg = "[microgrid]\n[[microgrid.inverter]]\nrating_va = 1e3\n[[window]]\nname = \"w\"\nt0_s = 1.0\nt1_s = 2.0\n";
  const sim::Scenario sc = sim::ParseScenario(With(mg + R"(
[acceptance.v]
check = "bus_v_band"
window = "w"
max_dev_pct = 5.0
[acceptance.f]
check = "bus_f_band"
during = "run"
min_hz = 47.5
max_hz = 50.0
[acceptance.q]
check = "q_share"
window = "w"
max_err_pct = 5.0
[acceptance.b]
check = "breaker"
window = "w"
expect = "open"
)"), "s.toml");
  ASSERT_EQ(sc.acceptance.size(), 4u);
  EXPECT_EQ(sc.acceptance[0].check, sim::CheckKind::kBusVBand);
  EXPECT_EQ(sc.acceptance[1].limit_min, 47.5);
  EXPECT_EQ(sc.acceptance[1].limit, 50.0);
  EXPECT_EQ(sc.acceptance[2].check, sim::CheckKind::kQShare);
  EXPECT_EQ(sc.acceptance[3].expect, "open");
  for (const auto& c : sc.acceptance) EXPECT_TRUE(sim::IsBusCheck(c.check)) << c.name;
  auto err = [&](const std::string& text) { return test::ScenarioError(With(text)); };
  // Not a microgrid: refused, naming the criterion and why.
  const std::string single = err("[acceptance.q]\ncheck = \"q_share\"\nduring = \"run\"\nmax_err_pct = 5.0\n");
  EXPECT_NE(single.find("acceptance.q: check \"q_share\" is a bus-level check: only in a microgrid scenario"),
            std::string::npos) << single;
  // An unknown check, an unknown key, an inverted band, a breaker state that does not exist.
  EXPECT_NE(err(mg + "[acceptance.x]\ncheck = \"bus_q\"\nwindow = \"w\"\n").find("\"bus_q\" is not a check"), std::string::npos);
  EXPECT_NE(err(mg + "[acceptance.x]\ncheck = \"q_share\"\nwindow = \"w\"\nmax_err_pct = 5.0\nmax_pct = 1.0\n").find("max_pct"),
            std::string::npos);
  EXPECT_NE(err(mg + "[acceptance.x]\ncheck = \"bus_f_band\"\nwindow = \"w\"\nmin_hz = 50.0\nmax_hz = 49.0\n").find("must be > min_hz"),
            std::string::npos);
  EXPECT_NE(err(mg + "[acceptance.x]\ncheck = \"breaker\"\nwindow = \"w\"\nexpect = \"ajar\"\n").find("expect"),
            std::string::npos);
  // during = "load_step" needs a load step.
  EXPECT_NE(err(mg + "[acceptance.x]\ncheck = \"bus_v_recovery\"\nduring = \"load_step\"\nmax_s = 0.1\n").find("no load_step event"),
            std::string::npos);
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
  sim::MicrogridScenarioPlant p(sc, test::ShippedConfig().pc, plant::PlantSolverKind::kExact, 0.0);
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
  sim::MicrogridScenarioPlant p(sc, test::ShippedConfig().pc, plant::PlantSolverKind::kExact, 0.0);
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
