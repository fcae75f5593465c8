// Scenario files: every shipped file loads; every documented error names file, line and key.
#include <gtest/gtest.h>

#include <filesystem>

#include "config/config_reader.hpp"
#include "sim/scenario.hpp"
#include "scenario_test_util.hpp"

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

TEST(Scenario, EveryShippedScenarioLoads) {
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(SVOC_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".toml" || e.path().parent_path().filename() == "envelope") continue;  // matrices
    EXPECT_NO_THROW(sim::LoadScenario(e.path().string())) << e.path();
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
      {"t_s = 0.5", "t_s = 5.0", "grid[0].t_s: 5 is out of range [0, 2] s"},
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

TEST(Scenario, PhaseSetsParse) {
  std::array<bool, 3> p{};
  for (const char* ok : {"a", "b", "c", "ab", "bc", "ca", "abc"}) EXPECT_TRUE(sim::ParsePhases(ok, &p)) << ok;
  for (const char* bad : {"", "d", "aa", "abcd", "A"}) EXPECT_FALSE(sim::ParsePhases(bad, &p)) << bad;
}

}  // namespace
}  // namespace svoc::test
