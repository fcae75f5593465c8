// Test matrices (sim/matrix.hpp): the shipped matrices cover what they claim, every generated case is
// a scenario carrying its family's criteria, and every documented error names the matrix's file,
// line and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/sim/matrix.hpp"

namespace svoc::test {
namespace {

const std::string kDir = std::string(SVOC_SOURCE_DIR) + "/scenarios/envelope/";

std::size_t CountIf(const sim::Matrix& m, const std::string& family,
                    const std::function<bool(const sim::MatrixCase&)>& pred = nullptr) {
  std::size_t n = 0;
  for (const auto& c : m.cases)
    if (c.family == family && (!pred || pred(c))) ++n;
  return n;
}

TEST(Matrix, EveryShippedMatrixLoadsAndEveryCaseFitsTheShippedController) {
  const control::ControllerParams cp =
      config::LoadControllerParamsFromFile(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(kDir)) {
    if (e.path().extension() != ".toml") continue;
    sim::Matrix m;
    ASSERT_NO_THROW(m = sim::LoadMatrix(e.path().string(), {})) << e.path();
    for (const auto& c : m.cases) EXPECT_NO_THROW(sim::CheckScenarioFits(c.scenario, cp)) << c.name;
    ++n;
  }
  EXPECT_GE(n, 2);
}

TEST(Matrix, TheDefaultMatrixCoversTheRideThroughEnvelope) {
  const sim::Matrix m = sim::LoadMatrix(kDir + "default.toml", {});
  EXPECT_GE(m.cases.size(), 600u);
  // Every phase set x residual 0, 0.05, 0.1, 0.2 ... 0.9 x jump -60 .. +60 x 150 ms and 1 s.
  std::set<std::string> phases, residuals, jumps, durations;
  for (const auto& c : m.cases) {
    if (c.family != "fault") continue;
    phases.insert(c.params.at("phases"));
    residuals.insert(c.params.at("residual_pu"));
    jumps.insert(c.params.at("phase_jump_deg"));
    durations.insert(c.params.at("fault_s"));
  }
  EXPECT_EQ(phases, (std::set<std::string>{"a", "b", "c", "ab", "bc", "ca", "abc"}));
  EXPECT_EQ(residuals.size(), 11u);
  EXPECT_TRUE(residuals.count("0.0") && residuals.count("0.05") && residuals.count("0.9"));
  EXPECT_EQ(jumps, (std::set<std::string>{"-60.0", "-30.0", "0.0", "30.0", "60.0"}));
  EXPECT_EQ(durations, (std::set<std::string>{"0.15", "1.0"}));
  EXPECT_EQ(CountIf(m, "fault"), 7u * 11u * 5u * 2u);
  // Frequency steps to 47.5 .. 51.5 Hz, ramps at +-0.5, +-1, +-2 Hz/s, with and without the load.
  std::set<std::string> steps, rocofs;
  for (const auto& c : m.cases) {
    if (c.family == "freq_step") steps.insert(c.params.at("frequency_hz"));
    if (c.family == "freq_ramp") rocofs.insert(c.params.at("rocof_hz_s"));
  }
  EXPECT_EQ(steps, (std::set<std::string>{"47.5", "49.0", "49.5", "50.5", "51.0", "51.5"}));
  EXPECT_EQ(rocofs, (std::set<std::string>{"-2.0", "-1.0", "-0.5", "0.5", "1.0", "2.0"}));
  auto loaded = [](const sim::MatrixCase& c) { return c.params.at("load") == "true"; };
  for (const char* f : {"freq_step", "freq_ramp", "setpoint"}) {
    EXPECT_GT(CountIf(m, f, loaded), 0u) << f;
    EXPECT_GT(CountIf(m, f, [&](const sim::MatrixCase& c) { return !loaded(c); }), 0u) << f;
  }
  EXPECT_GT(CountIf(m, "fault_load", loaded), 0u);
  EXPECT_GT(CountIf(m, "setpoint_fault"), 0u);
  EXPECT_GT(CountIf(m, "double_fault"), 0u);
  // Ramps end at the band edges and are held >= 1 s.
  for (const auto& c : m.cases) {
    if (c.family != "freq_ramp") continue;
    const auto& g = c.scenario.grid;
    ASSERT_EQ(g.size(), 2u);
    EXPECT_DOUBLE_EQ(*g[0].frequency_hz, c.params.at("rocof_hz_s")[0] == '-' ? 47.5 : 51.5);
    EXPECT_GE(g[1].t_s - (g[0].t_s + g[0].ramp_s), 1.0) << c.name;
  }
}

TEST(Matrix, EveryCaseIsAScenarioWithExactlyItsFamilysCriteria) {
  const sim::Matrix m = sim::LoadMatrix(kDir + "ci.toml", {"out/cases", 50.0});
  const std::regex name("^[a-z0-9_]+$");
  std::set<std::string> seen;
  for (const auto& c : m.cases) {
    EXPECT_TRUE(std::regex_match(c.name, name)) << c.name;
    EXPECT_TRUE(seen.insert(c.name).second) << "twice: " << c.name;
    EXPECT_EQ(c.file, "out/cases/" + c.name + ".toml");
    EXPECT_EQ(c.text.find("families"), std::string::npos) << c.name;
    const sim::Scenario sc = sim::ParseScenario(c.text, c.file);  // what svoc-sim reads
    std::set<std::string> names;
    for (const auto& k : sc.acceptance) names.insert(k.name);
    EXPECT_TRUE(names.count("no_trip")) << c.name;
    const bool fault_like = c.family == "fault" || c.family == "fault_load" || c.family == "double_fault";
    EXPECT_EQ(names.count("faulty_i_rms") == 1, fault_like || c.family == "setpoint_fault") << c.name;
    EXPECT_EQ(names.count("sync") == 1, c.family == "freq_step" || c.family == "freq_ramp") << c.name;
  }
}

std::string Error(const std::string& text) {
  try {
    sim::ParseMatrix(text, "m.toml", {});
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kGood = R"(name = "t"
[acceptance.no_trip]
check = "trip"
[acceptance.healthy]
check = "p_band"
during = "fault"
phases = "healthy"
band_pct = 5.0
families = ["f"]
[[family]]
name = "f"
kind = "fault"
phases = ["a"]
residual_pu = [0.1]
duration_s = [0.15]
[[family]]
name = "s"
kind = "frequency_step"
frequency_hz = [49.0]
)";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

TEST(Matrix, ErrorsNameTheMatrixFileLineAndKey) {
  ASSERT_EQ(Error(kGood), "");
  struct Case {
    std::string from, to, expect;
  };
  const std::vector<Case> cases{
      {"name = \"t\"", "name = \"t\"\ncolour = 1", "m.toml:2:10: colour: unknown key"},
      {"kind = \"fault\"", "kind = \"faults\"", "family[0].kind: \"faults\" is not allowed"},
      {"residual_pu = [0.1]", "residual_pu = [1.5]", "family[0].residual_pu: element 0 = 1.5 is out of range [0, 1.2] pu"},
      {"phases = [\"a\"]", "phases = [\"x\"]", "family[0].phases: \"x\" is not a phase set"},
      {"duration_s = [0.15]", "duration_s = [0.15]\nramp = 1", "family[0].ramp: unknown key"},
      {"families = [\"f\"]", "families = [\"g\"]", "m.toml:4:1: acceptance.healthy: families: \"g\" is not a [[family]]"},
      // A criterion anchored on faults, applied to a family without any: the matrix's line, and the case.
      {"families = [\"f\"]", "families = [\"f\", \"s\"]",
       "m.toml:4:1: acceptance.healthy: the scenario has no fault event (during = \"fault\") (family s, case s_f49)"},
      {"name = \"s\"", "name = \"f\"", "family \"f\" is defined twice"},
      {"frequency_hz = [49.0]", "frequency_hz = [49.0, 49.0]", "is generated twice"},
      {"name = \"t\"", "name = \"t\"\nacceptance_from = \"nowhere.toml\"", "acceptance_from: give acceptance_from or an [acceptance] table, not both"},
      {"frequency_hz = [49.0]", "frequency_hz = [56.0]", "out of range [45, 55] Hz"},
  };
  for (const auto& c : cases) {
    const std::string e = Error(Replace(kGood, c.from, c.to));
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.to << " -> " << e;
    EXPECT_EQ(e.rfind("m.toml:", 0), 0u) << e;
  }
  EXPECT_NE(Error("name = \"t\"\n").find("family: missing"), std::string::npos);
}

}  // namespace
}  // namespace svoc::test
