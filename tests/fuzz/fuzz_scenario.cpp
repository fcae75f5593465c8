// Fuzzes the scenario parser (rt_app/scenario/scenario.cpp ParseScenario, which LoadScenario calls with the
// file's text) and what svoc-fault does with a scenario: fault::PlanFromScenario, the bench limits of
// config/bench.toml (CheckLimits) and CompileScpi for every profile of config/scpi/.
// Invariants: the parser throws only config::ConfigError, whose message starts with the file name and a
// place; a parsed scenario obeys scenarios/README.md: duration in [0.01, 3600] s, events
// time-sorted inside [0, duration], each grid event on >= 1 phase, clear xor a change, values in range,
// setpoints finite, windows inside the run and >= 20 ms long, the name a safe folder name, the
// documented limits held; checking it against a controller's rating (CheckScenarioFits) throws only a
// ConfigError naming the file and a line; the plan ends with every phase at
// nominal; the fault tool's later stages throw only InputError (naming an argument, the profile or a
// limit), and compiled SCPI lines are single lines with every placeholder filled in.
#include <string>
#include <vector>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/control/params.hpp"
#include "rt_app/control/setpoints.hpp"
#include "rt_app/fault/bench.hpp"
#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/plan.hpp"
#include "rt_app/fault/scpi_profile.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc;
using svoc::fuzz::InRange;

namespace {
struct Tools {
  fault::Bench bench;
  std::vector<fault::ScpiProfile> profiles;
};
Tools& Get() {
  static Tools* t = [] {
    auto* k = new Tools;
    k->bench = fault::LoadBench(SVOC_SOURCE_DIR "/config/bench.toml");
    for (const char* p : {"ametek_ci", "chroma_61800", "pacific_power"})
      k->profiles.push_back(fault::LoadProfile(std::string(SVOC_SOURCE_DIR "/config/scpi/") + p + ".toml"));
    return k;
  }();
  return *t;
}

void CheckSetpoint(const PowerSetpoint& sp) {
  for (int x = 0; x < 3; ++x) FUZZ_CHECK(std::isfinite(sp.p_w[x]) && std::isfinite(sp.q_var[x]), "setpoint not finite");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::Scenario sc;
  try {
    sc = sim::ParseScenario(text, "fuzz.toml");
  } catch (const config::ConfigError& e) {
    const std::string m = e.what();
    FUZZ_CHECK(svoc::fuzz::StartsWith(m, "fuzz.toml:") && m.size() > 12, "error names no place: \"%s\"", m.c_str());
    return 0;
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "not a ConfigError: %s", e.what());
  }
  FUZZ_CHECK(InRange(sc.duration_s, 0.01, 3600.0), "duration %g", sc.duration_s);
  FUZZ_CHECK(sim::IsSafeName(sc.name) && sc.name.find('/') == std::string::npos && sc.name != "..", "name \"%s\"",
             sc.name.c_str());
  FUZZ_CHECK(sc.setpoints.size() + sc.grid.size() <= sim::kMaxScenarioEvents &&
                 sc.windows.size() <= sim::kMaxScenarioWindows && size <= sim::kMaxScenarioBytes,
             "over the limits: %zu events, %zu windows, %zu bytes", sc.setpoints.size() + sc.grid.size(),
             sc.windows.size(), size);
  {
    control::ControllerParams cp;
    cp.s_rated_va = 1000.0;
    try {
      sim::CheckScenarioFits(sc, cp);
    } catch (const config::ConfigError& e) {
      const std::string m = e.what();
      FUZZ_CHECK(svoc::fuzz::StartsWith(m, "fuzz.toml:") && m.find("rejected") != std::string::npos,
                 "rating error names no place: \"%s\"", m.c_str());
    }
  }
  CheckSetpoint(sc.initial);
  double t = 0.0;
  for (const auto& s : sc.setpoints) {
    FUZZ_CHECK(InRange(s.t_s, 0.0, sc.duration_s) && s.t_s >= t, "setpoint time %g", s.t_s);
    t = s.t_s;
    CheckSetpoint(s.sp);
  }
  t = 0.0;
  for (const auto& g : sc.grid) {
    FUZZ_CHECK(InRange(g.t_s, 0.0, sc.duration_s) && g.t_s >= t, "grid event time %g", g.t_s);
    t = g.t_s;
    FUZZ_CHECK(g.phases[0] || g.phases[1] || g.phases[2], "no phase");
    FUZZ_CHECK(g.clear != (g.residual_pu || g.phase_jump_deg || g.frequency_hz), "clear xor a change");
    FUZZ_CHECK(!g.residual_pu || InRange(*g.residual_pu, 0.0, 1.2), "residual");
    FUZZ_CHECK(!g.phase_jump_deg || InRange(*g.phase_jump_deg, -180.0, 180.0), "jump");
    FUZZ_CHECK(!g.frequency_hz || InRange(*g.frequency_hz, 45.0, 55.0), "frequency");
    FUZZ_CHECK(InRange(g.ramp_s, 0.0, 60.0) && !g.label.empty(), "ramp / label");
  }
  for (const auto& w : sc.windows)
    FUZZ_CHECK(InRange(w.t0_s, 0.0, sc.duration_s) && InRange(w.t1_s, 0.0, sc.duration_s) && w.t1_s > w.t0_s + 0.02,
               "window %s", w.name.c_str());

  // svoc-fault's later stages.
  Tools& tools = Get();
  const fault::Plan plan = fault::PlanFromScenario(sc, 0.0);
  std::array<bool, 3> off{};
  for (const auto& g : plan.grid)
    for (int x = 0; x < 3; ++x)
      if (g.phases[x]) off[x] = !g.clear;
  FUZZ_CHECK(!off[0] && !off[1] && !off[2], "the plan leaves a phase away from nominal");
  try {
    fault::CheckLimits(plan, tools.bench.limits, 50.0);
  } catch (const fault::InputError& e) {
    FUZZ_CHECK(std::string(e.what()).size() > 10, "empty limit error");
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "CheckLimits threw a non-InputError: %s", e.what());
  }
  for (const auto& prof : tools.profiles) {
    try {
      const auto steps = fault::CompileScpi(prof, plan, 230.0, 50.0);
      double ts = -1e300;
      for (const auto& st : steps) {
        FUZZ_CHECK(std::isfinite(st.t_s) && st.t_s >= ts && std::isfinite(st.busy_s), "%s: step time %g",
                   prof.name.c_str(), st.t_s);
        ts = st.t_s;
        for (const auto& l : st.lines) {
          FUZZ_CHECK(!l.empty() && l.find('\n') == std::string::npos && l.find('{') == std::string::npos &&
                         l.find("nan") == std::string::npos && l.find("inf") == std::string::npos,
                     "%s: bad SCPI line \"%s\"", prof.name.c_str(), l.c_str());
        }
      }
    } catch (const fault::InputError& e) {
      FUZZ_CHECK(std::string(e.what()).size() > 10, "empty InputError");
    } catch (const std::exception& e) {
      FUZZ_CHECK(false, "%s: CompileScpi threw a non-InputError: %s", prof.name.c_str(), e.what());
    }
  }
  return 0;
}
