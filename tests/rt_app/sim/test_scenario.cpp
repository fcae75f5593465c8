// Scenario files: every shipped file loads; every documented error names file, line and key.
#include <gtest/gtest.h>

#include <filesystem>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "tests/support/scenario_test_util.hpp"

namespace svoc::test {
namespace {

const std::string kGood = R"(
name = "t"
duration_s = 2.0
[initial]
p_total_w = 600.0
[[setpoint]]
t_s = 1.0
p_w = [100.0, 200.0, 300.0]
[[grid]]
t_s = 0.5
phases = "bc"
residual_pu = 0.1
ramp_s = 0.01
[[grid]]
t_s = 0.8
phases = "bc"
clear = true
[[window]]
name = "w"
t0_s = 0.6
t1_s = 0.8
)";

std::string Error(const std::string& text) { return ScenarioError(text); }

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

TEST(Scenario, GoodFileParses) {
  const auto sc = sim::ParseScenario(kGood, "s.toml");
  EXPECT_EQ(sc.name, "t");
  EXPECT_DOUBLE_EQ(sc.initial.p_w[0], 200.0);
  ASSERT_EQ(sc.setpoints.size(), 1u);
  EXPECT_DOUBLE_EQ(sc.setpoints[0].sp.p_w[2], 300.0);
  ASSERT_EQ(sc.grid.size(), 2u);
  EXPECT_TRUE(sc.grid[0].phases[1] && sc.grid[0].phases[2] && !sc.grid[0].phases[0]);
  EXPECT_TRUE(sc.grid[1].clear);
}

TEST(Scenario, EveryShippedScenarioLoadsAndFitsTheShippedController) {
  const control::ControllerParams cp =
      config::LoadControllerParamsFromFile(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(SVOC_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".toml" || e.path().parent_path().filename() == "envelope") continue;  // matrices
    EXPECT_NO_THROW(sim::LoadScenario(e.path().string(), cp)) << e.path();
    ++n;
  }
  EXPECT_GE(n, 10);
}

TEST(Scenario, ErrorsNameFileLineAndKey) {
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases{
      {"phases = \"bc\"\nresidual_pu", "phases = \"bd\"\nresidual_pu", "grid[0].phases: \"bd\" is not a phase set"},
      {"residual_pu = 0.1", "residual_pu = 1.5", "grid[0].residual_pu: 1.5 is out of range [0, 1.2] pu"},
      {"residual_pu = 0.1", "residual_pu = -0.1", "out of range [0, 1.2] pu"},
      {"residual_pu = 0.1", "residual_pu = nan", "not finite"},
      {"ramp_s = 0.01", "ramp_s = -1.0", "grid[0].ramp_s"},
      {"t_s = 0.5", "t_s = 5.0", "grid[0].t_s: 5.0 is out of range [0, 2] s"},
      {"duration_s = 2.0\n", "", "duration_s: missing"},
      {"p_w = [100.0, 200.0, 300.0]", "p_w = [100.0, 200.0]", "setpoint[0].p_w"},
      {"t1_s = 0.8", "t1_s = 0.61", "must be at least one cycle"},
      {"clear = true", "clear = true\nresidual_pu = 0.5", "a clear event restores nominal"},
      {"name = \"w\"", "name = \"w\"\ncolour = 1", "window[0].colour: unknown key"},
      {"p_total_w = 600.0", "p_total_w = \"lots\"", "is not a number"},
  };
  for (const auto& c : cases) {
    const std::string e = Error(Replace(kGood, c.from, c.to));
    EXPECT_NE(e.find(c.expect), std::string::npos) << "case " << c.to << " -> " << e;
    EXPECT_EQ(e.rfind("s.toml:", 0), 0u) << e;
  }
  EXPECT_NE(Error("name = \"x\"\nduration_s = = 1").find("s.toml:2:"), std::string::npos);
}

TEST(Scenario, OnlySafeNamesNameAnOutputFolder) {
  for (const char* ok : {"t", "fig11_fault_a_0p1", "IEC-61000.4.34", "0p5"}) EXPECT_TRUE(sim::IsSafeName(ok)) << ok;
  for (const std::string& bad : std::vector<std::string>{"", ".", "..", "../../etc/x", "a/b", "-rf", ".hidden", "_x", "a b", "a\tb", "a\nb",
                                "caf\xc3\xa9", std::string(65, 'n')}) {
    EXPECT_FALSE(sim::IsSafeName(bad)) << bad;
  }
  EXPECT_TRUE(sim::IsSafeName(std::string(64, 'n')));
  const std::string e = Error(Replace(kGood, "name = \"t\"", "name = \"../../etc/x\""));
  EXPECT_NE(e.find("s.toml:2:8: name: \"../../etc/x\" is not allowed"), std::string::npos) << e;
  const std::string c = Error(Replace(kGood, "name = \"t\"", "name = \"bell\\u0007\""));
  EXPECT_NE(c.find("\"bell\\x07\" is not allowed"), std::string::npos) << c;  // escaped, never raw
}

TEST(Scenario, AMisspeltKeyIsNamedBeforeTheErrorItCauses) {
  const std::string g = Error(Replace(kGood, "residual_pu = 0.1", "residul_pu = 0.1"));
  EXPECT_NE(g.find("s.toml:12:14: grid[0].residul_pu: unknown key (misspelt? did you mean residual_pu?)"),
            std::string::npos) << g;
  EXPECT_EQ(g.find("changes nothing"), std::string::npos) << g;
  const std::string i = Error(Replace(kGood, "p_total_w = 600.0", "p_totl_w = 600.0"));
  EXPECT_NE(i.find("initial.p_totl_w: unknown key (misspelt? did you mean p_total_w?)"), std::string::npos) << i;
  const std::string d = Error(Replace(kGood, "duration_s = 2.0", "Duration_s = 2.0"));
  EXPECT_NE(d.find("Duration_s: unknown key (misspelt? did you mean duration_s?)"), std::string::npos) << d;
  // A key that is not a near miss of any is still reported, as before, by Finish().
  const std::string u = Error(Replace(kGood, "ramp_s = 0.01", "ramp_s = 0.01\ncolour = 1"));
  EXPECT_NE(u.find("grid[0].colour: unknown key"), std::string::npos) << u;
}

TEST(Scenario, AFileOverTheDocumentedLimitsIsRefused) {
  std::string events = kGood;
  for (std::size_t i = 0; i < sim::kMaxScenarioEvents; ++i) events += "[[grid]]\nt_s = 1.0\nphases = \"a\"\nclear = true\n";
  const std::string e = Error(events);  // 2 + 1000 grid events + 1 setpoint
  EXPECT_NE(e.find("1 [[setpoint]] + 1002 [[grid]] events: over the limit of 1000 events"), std::string::npos) << e;
  std::string windows = kGood;
  for (std::size_t i = 0; i < sim::kMaxScenarioWindows; ++i) {
    windows += "[[window]]\nname = \"w" + std::to_string(i) + "\"\nt0_s = 0.1\nt1_s = 0.5\n";
  }
  EXPECT_NE(Error(windows).find("101 [[window]] tables: over the limit of 100"), std::string::npos);
  const std::string big = Error(kGood + "# " + std::string(sim::kMaxScenarioBytes, 'x') + "\n");
  EXPECT_NE(big.find("over the limit of 1048576 bytes"), std::string::npos) << big;
  // At the limit: fine.
  std::string at = kGood;
  for (std::size_t i = 0; i + 3 < sim::kMaxScenarioEvents; ++i) at += "[[grid]]\nt_s = 1.0\nphases = \"a\"\nclear = true\n";
  EXPECT_EQ(Error(at), "");
}

TEST(Scenario, ASetpointOverTheRatingIsRefusedAtLoadWithItsLine) {
  control::ControllerParams cp;
  cp.s_rated_va = 1000.0;  // 333 VA per phase
  auto fits = [&](const std::string& text) {
    try {
      sim::CheckScenarioFits(sim::ParseScenario(text, "s.toml"), cp);
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(fits(kGood), "");
  const std::string i = fits(Replace(kGood, "p_total_w = 600.0", "p_total_w = 1200.0"));
  EXPECT_NE(i.find("s.toml:4:1: initial: setpoint rejected: phase a apparent power"), std::string::npos) << i;
  EXPECT_NE(i.find("exceeds the per-phase rating"), std::string::npos) << i;
  const std::string s = fits(Replace(kGood, "p_w = [100.0, 200.0, 300.0]", "p_w = [100.0, 200.0, 400.0]"));
  EXPECT_NE(s.find("s.toml:6:1: setpoint at t_s = 1.000000: setpoint rejected: phase c"), std::string::npos) << s;
}

TEST(Scenario, PhaseSetsParse) {
  std::array<bool, 3> p{};
  for (const char* ok : {"a", "b", "c", "ab", "bc", "ca", "abc"}) EXPECT_TRUE(sim::ParsePhases(ok, &p)) << ok;
  for (const char* bad : {"", "d", "aa", "abcd", "A"}) EXPECT_FALSE(sim::ParsePhases(bad, &p)) << bad;
}

}  // namespace
}  // namespace svoc::test
