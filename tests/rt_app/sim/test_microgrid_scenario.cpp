// Microgrid scenario files ([microgrid], [[breaker]], [[load_step]]) and the per-rating controller
// (scenarios/README.md "Microgrid"); the synchronism check and the N-branch scenario plant are tested
// with their sources in tests/plant_hil/playback/.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "plant_hil/playback/microgrid_player.hpp"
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

}  // namespace
}  // namespace svoc
