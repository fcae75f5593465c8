// svoc-fault's data files: every preset and example config is loaded and validated; the bench limits
// and the profile loader reject what they must.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <filesystem>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/fault/bench.hpp"
#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/plan.hpp"
#include "rt_app/fault/scpi_profile.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "tests/support/fault_test_util.hpp"

namespace svoc::fault {
namespace {

namespace fs = std::filesystem;
const std::string kSrc = SVOC_SOURCE_DIR;

bool Has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

std::vector<std::string> Files(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".toml") v.push_back(e.path().string());
  std::sort(v.begin(), v.end());
  return v;
}

TEST(FaultConfig, TheShippedBenchTableLoads) {
  const Bench b = LoadBench(kSrc + "/config/bench.toml");
  EXPECT_EQ(b.target.kind, "scpi-tcp");
  EXPECT_EQ(b.target.port, 5025);
  EXPECT_DOUBLE_EQ(b.target.nominal_v_rms, 50.0);
  EXPECT_EQ(b.limits.allowed_phases.size(), 7u);
  EXPECT_FALSE(b.limits.allow_open_ended);
  EXPECT_TRUE(fs::exists(kSrc + "/config/scpi/" + b.target.profile + ".toml"));
}

TEST(FaultConfig, EveryScpiProfileLoadsAndCitesItsManual) {
  const auto files = Files(kSrc + "/config/scpi");
  ASSERT_EQ(files.size(), 3u);
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    const ScpiProfile p = LoadProfile(f);
    EXPECT_FALSE(p.idn_pattern.empty());
    EXPECT_FALSE(p.manual.empty());
    for (const ScpiOp* op : {&p.status, &p.step, &p.pulse, &p.abort, &p.restore}) {
      EXPECT_TRUE(op->present);
      EXPECT_GE(op->manual.size(), 8u);
    }
    EXPECT_EQ(fs::path(f).stem().string(), p.name);
  }
}

// Every paper case and preset: loads, and compiles for every vendor profile within config/bench.toml.
TEST(FaultConfig, EveryPresetLoadsCompilesAndPassesTheBenchLimits) {
  const Bench b = LoadBench(kSrc + "/config/bench.toml");
  std::vector<ScpiProfile> profiles;
  for (const auto& f : Files(kSrc + "/config/scpi")) profiles.push_back(LoadProfile(f));
  int n = 0;
  for (const char* dir : {"/scenarios/paper", "/scenarios/presets"}) {
    for (const auto& f : Files(kSrc + dir)) {
      SCOPED_TRACE(f);
      const sim::Scenario sc = sim::LoadScenario(f);
      const Plan plan = PlanFromScenario(sc, 0.0);
      EXPECT_NO_THROW(CheckLimits(plan, b.limits, 50.0));
      for (const auto& p : profiles) {
        std::vector<ScpiStep> steps;
        ASSERT_NO_THROW(steps = CompileScpi(p, plan, 50.0, 50.0)) << p.name;
        for (const auto& st : steps) EXPECT_FALSE(st.lines.empty());
      }
      ++n;
    }
  }
  EXPECT_EQ(n, 10 + 11);
}

// The presets are exactly the IEC 61000-4-34 class 3 dips and the LVRT matrix of the standards' tables.
TEST(FaultConfig, PresetsMatchTheStandardsTables) {
  struct Want { const char* name; const char* phases; double res; double dur_s; };
  const Want want[] = {
      {"iec61000_4_34_c3_0pct_0p5cyc", "abc", 0.0, 0.010}, {"iec61000_4_34_c3_0pct_1cyc", "abc", 0.0, 0.020},
      {"iec61000_4_34_c3_40pct_10cyc", "abc", 0.4, 0.200}, {"iec61000_4_34_c3_70pct_25cyc", "abc", 0.7, 0.500},
      {"iec61000_4_34_c3_80pct_250cyc", "abc", 0.8, 5.000},
      {"lvrt_3ph_25pct_760ms", "abc", 0.25, 0.760},        {"lvrt_3ph_50pct_1982ms", "abc", 0.5, 1.982},
      {"lvrt_3ph_75pct_2796ms", "abc", 0.75, 2.796},       {"lvrt_2ph_25pct_915ms", "bc", 0.25, 0.915},
      {"lvrt_2ph_50pct_2305ms", "bc", 0.5, 2.305},         {"lvrt_2ph_75pct_3000ms", "bc", 0.75, 3.000}};
  for (const Want& w : want) {
    SCOPED_TRACE(w.name);
    const sim::Scenario sc = sim::LoadScenario(kSrc + "/scenarios/presets/" + w.name + ".toml");
    EXPECT_EQ(sc.name, w.name);
    ASSERT_EQ(sc.grid.size(), 2u);
    EXPECT_EQ(sim::PhasesName(sc.grid[0].phases), w.phases);
    EXPECT_DOUBLE_EQ(*sc.grid[0].residual_pu, w.res);
    EXPECT_TRUE(sc.grid[1].clear);
    EXPECT_NEAR(sc.grid[1].t_s - sc.grid[0].t_s, w.dur_s, 1e-9);
    EXPECT_GT(sc.duration_s, sc.grid[1].t_s);
  }
}

// ---- bench limits: each limit, checked before anything is sent ----
BenchLimits Limits() {
  BenchLimits l = LoadBench(test::BenchFile("limits.toml", 0.05, 3.0, false, R"(["a", "bc", "abc"])", 4)).limits;
  return l;
}
Plan Sag(const char* ph, double res, std::optional<double> for_s) {
  SagArgs a;
  sim::ParsePhases(ph, &a.phases);
  a.residual_pu = res;
  a.for_s = for_s;
  return MakeSagPlan(a);
}
void ExpectViolation(const Plan& p, const BenchLimits& l, const std::string& key) {
  try {
    CheckLimits(p, l, 50.0);
    ADD_FAILURE() << "no violation of " << key;
  } catch (const InputError& e) {
    EXPECT_TRUE(Has(e.what(), "limit violation")) << e.what();
    EXPECT_TRUE(Has(e.what(), "limits." + key)) << e.what();
    EXPECT_TRUE(Has(e.what(), "nothing sent")) << e.what();
    EXPECT_EQ(e.exit_code(), kExitInput);
  }
}

TEST(FaultBench, EachBenchLimitRefusesAPlanThatExceedsIt) {
  const BenchLimits l = Limits();
  EXPECT_NO_THROW(CheckLimits(Sag("a", 0.1, 1.0), l, 50.0));
  ExpectViolation(Sag("a", 0.02, 1.0), l, "min_residual_pu");
  ExpectViolation(Sag("a", 1.15, 1.0), l, "max_residual_pu");
  ExpectViolation(Sag("a", 0.1, 3.5), l, "max_duration_s");
  ExpectViolation(Sag("a", 0.1, std::nullopt), l, "allow_open_ended");
  ExpectViolation(Sag("b", 0.1, 1.0), l, "allowed_phases");
  ExpectViolation(Sag("ca", 0.1, 1.0), l, "allowed_phases");
  Plan many;
  for (int k = 0; k < 3; ++k) {
    Plan s = Sag("a", 0.5, 0.1);
    for (auto e : s.grid) {
      e.t_s += k * 1.0;
      many.grid.push_back(e);
    }
  }
  ExpectViolation(many, l, "max_events_per_minute");  // 6 events in 3 s > 4
  SagArgs f;
  f.phases = {true, true, true};
  f.frequency_hz = 48.0;
  f.for_s = 1.0;
  ExpectViolation(MakeSagPlan(f), l, "max_frequency_step_hz");
}

TEST(FaultBench, MalformedBenchNamesFileLineAndKey) {
  const std::string bad = test::TempFile("badbench.toml", "[target]\nkind = \"scpi-tcp\"\nprofile = \"x\"\n"
                                                          "nominal_v_rms = 50.0\nnominal_hz = 50.0\n"
                                                          "[limits]\nmin_residual_pu = 0.0\nmax_residual_pu = 1.1\n"
                                                          "max_duration_s = 5.0\nallow_open_ended = false\n"
                                                          "allowed_phases = [\"a\"]\nmax_events_per_minute = 5\n"
                                                          "max_frequency_step_hz = 1.0\nmax_durration_s = 1.0\n");
  try {
    LoadBench(bad);
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_TRUE(Has(e.what(), "badbench.toml:14")) << e.what();
    EXPECT_TRUE(Has(e.what(), "max_durration_s")) << e.what();
  }
  const std::string phases = test::BenchFile("badphases.toml", 0.0, 5.0, false, R"(["a", "ad"])");
  EXPECT_THROW(LoadBench(phases), config::ConfigError);
  const std::string kind = test::TempFile("badkind.toml", "[target]\nkind = \"gpib\"\n");
  EXPECT_THROW(LoadBench(kind), config::ConfigError);
}

TEST(FaultProfile, RejectsUnknownPlaceholderAndMissingCitation) {
  const std::string base = "[profile]\nname = \"t\"\nvendor = \"v\"\nmanual = \"m\"\nidn_pattern = \"x\"\nterminator = \"LF\"\n";
  const std::string ops_ok = "[ops.status]\nmanual = \"status manual\"\nbefore = [\"X?\"]\n"
                             "[ops.pulse]\nmanual = \"pulse manual\"\nbefore = [\"P {dwell_list}\"]\n"
                             "[ops.abort]\nmanual = \"abort manual\"\nbefore = [\"A\"]\n"
                             "[ops.restore]\nmanual = \"restore manual\"\nper_phase = [\"R {phase} {v_nom}\"]\n";
  EXPECT_NO_THROW(LoadProfile(test::TempFile("p_ok.toml", base + ops_ok + "[ops.step]\nmanual = \"step manual\"\nper_phase = [\"S {phase} {v}\"]\n")));
  try {
    LoadProfile(test::TempFile("p_bad.toml", base + ops_ok + "[ops.step]\nmanual = \"step manual\"\nper_phase = [\"S {phaze}\"]\n"));
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_TRUE(Has(e.what(), "ops.step.per_phase")) << e.what();
    EXPECT_TRUE(Has(e.what(), "{phaze}")) << e.what();
  }
  // {phase} is not available in a once-scope line.
  EXPECT_THROW(LoadProfile(test::TempFile("p_scope.toml", base + ops_ok + "[ops.step]\nmanual = \"step manual\"\nbefore = [\"S {phase}\"]\n")),
               config::ConfigError);
  EXPECT_THROW(LoadProfile(test::TempFile("p_cite.toml", base + ops_ok + "[ops.step]\nper_phase = [\"S {v}\"]\n")),
               config::ConfigError);
  EXPECT_THROW(LoadProfile(test::TempFile("p_miss.toml", base + ops_ok)), config::ConfigError);  // no [ops.step]
  EXPECT_THROW(LoadProfile(test::TempFile("p_re.toml", "[profile]\nname = \"t\"\nvendor = \"v\"\nmanual = \"m\"\n"
                                                       "idn_pattern = \"(\"\nterminator = \"LF\"\n" + ops_ok)),
               config::ConfigError);
}

// Event model -> SCPI: a scenario with a sag that is not cleared is programmed as an immediate step.
TEST(FaultProfile, OpenEndedSagIsAStepAndClearRestores) {
  const ScpiProfile p = LoadProfile(kSrc + "/config/scpi/chroma_61800.toml");
  Plan plan = Sag("a", 0.5, std::nullopt);
  Plan clear = MakeClearPlan({true, false, false}, 0.0, 0.0);
  clear.grid[0].t_s = 1.0;
  plan.grid.push_back(clear.grid[0]);
  plan.grid.push_back(plan.grid.back());  // a clear on a phase already at nominal is harmless
  plan.grid.back().t_s = 2.0;
  // The sag is followed by a clear of the same phases: it becomes one LIST transient.
  auto steps = CompileScpi(p, plan, 50.0, 50.0);
  ASSERT_EQ(steps.size(), 2u);
  EXPECT_NEAR(steps[0].busy_s, 1.001, 1e-9);
  // Without the clear it is an immediate step.
  steps = CompileScpi(p, Sag("a", 0.5, std::nullopt), 50.0, 50.0);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_EQ(steps[0].lines, (std::vector<std::string>{"OUTP:MODE FIXED", "INST:COUP NONE", "INST:NSEL 1", "VOLT:AC 25.00"}));
  EXPECT_EQ(RestoreLines(p, 50.0, 50.0),
            (std::vector<std::string>{"TRIG OFF", "OUTP:MODE FIXED", "INST:COUP NONE", "INST:NSEL 1", "VOLT:AC 50.00",
                                      "INST:NSEL 2", "VOLT:AC 50.00", "INST:NSEL 3", "VOLT:AC 50.00", "FREQ 50.00"}));
}

// Steps a -> 0.5 pu, then b -> 0.5 pu, then a clear of all phases were three immediate settings: a host
// that died in between (killed, power, a dropped ssh) left the phases sagged. Every amplitude
// deviation is now ONE transient on the source, whose last point is nominal: the source's own timer
// ends it, whatever happens to the host.
TEST(FaultProfile, EveryAmplitudeDeviationIsOneTransientTheSourceEndsByItself) {
  Plan plan = Sag("a", 0.5, std::nullopt);
  plan.grid[0].t_s = 0.2;
  Plan b = Sag("b", 0.5, std::nullopt);
  b.grid[0].t_s = 0.4;
  plan.grid.push_back(b.grid[0]);
  Plan clear = MakeClearPlan({true, true, true}, 0.0, 0.0);
  clear.grid[0].t_s = 1.5;
  plan.grid.push_back(clear.grid[0]);
  const ScpiProfile chroma = LoadProfile(kSrc + "/config/scpi/chroma_61800.toml");
  auto steps = CompileScpi(chroma, plan, 50.0, 50.0);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_DOUBLE_EQ(steps[0].t_s, 0.2);
  EXPECT_NEAR(steps[0].busy_s, 0.2 + 1.1 + 0.001, 1e-12);
  auto has = [&](const std::string& l) { return std::find(steps[0].lines.begin(), steps[0].lines.end(), l) != steps[0].lines.end(); };
  EXPECT_TRUE(has("LIST:DWEL 200.0,1100.0,1.0"));
  EXPECT_TRUE(has("LIST:VOLT:AC:END 25.00,25.00,50.00")) << "phase a";
  EXPECT_TRUE(has("LIST:VOLT:AC:END 50.00,25.00,50.00")) << "phase b";
  EXPECT_TRUE(has("LIST:VOLT:AC:END 50.00,50.00,50.00")) << "phase c at nominal throughout";
  const ScpiProfile pacific = LoadProfile(kSrc + "/config/scpi/pacific_power.toml");
  steps = CompileScpi(pacific, plan, 50.0, 50.0);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_NE(steps[0].lines[1].find("VSEG1,25.00,VSEG2,50.00,VSEG3,50.00"), std::string::npos) << steps[0].lines[1];
  EXPECT_NE(steps[0].lines[1].find("VSEG1,50.00,VSEG2,50.00,VSEG3,50.00,TSEG,0.0010,LAST"), std::string::npos)
      << "ends at nominal: " << steps[0].lines[1];
  // Open-ended (a bench that allows it): the source still ends it, after the bench's max_duration_s.
  steps = CompileScpi(chroma, Sag("a", 0.5, std::nullopt), 50.0, 50.0, 5.0);
  ASSERT_EQ(steps.size(), 1u);
  EXPECT_NEAR(steps[0].busy_s, 5.001, 1e-12);
}

}  // namespace
}  // namespace svoc::fault
