// Scenario files (TOML) for the offline simulator, the HIL plant and svoc-fault: what happens when.
// The format is documented in scenarios/README.md. LoadScenario() checks everything before anything
// runs and throws config::ConfigError naming the file, line, key, value and allowed range.
// NOT real-time safe (start-up only); the runner consumes the parsed, time-sorted event list.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/power_setpoint.hpp"
#include "sim/acceptance.hpp"

namespace svoc::control {
struct ControllerParams;
}

namespace svoc::sim {

// Limits (scenarios/README.md "Limits"): a file over them is refused (exit 2), before it can cost
// memory or write megabytes of metrics. A grid-code test sequence has tens of events.
inline constexpr std::size_t kMaxScenarioBytes = 1 << 20;  // the file, bytes
inline constexpr std::size_t kMaxScenarioEvents = 1000;    // [[setpoint]] + [[grid]]
inline constexpr std::size_t kMaxScenarioWindows = 100;    // [[window]]
inline constexpr std::size_t kMaxNameLength = 64;

// The scenario `name` names its output folder: 1..64 characters of A-Z a-z 0-9 . _ -, the first a
// letter or digit (so never "", ".", "..", a hidden or option-like name, a path or a control
// character).
bool IsSafeName(std::string_view name);

struct LoadSpec {          // RL load at the PCC, the same in every phase
  bool override_config = false;  // false: the plant's [plant] load_a/b/c are used as configured
  bool enabled = false;
  double r_ohm = 0.0;
  double l_h = 0.0;
};

struct SetpointEvent {
  double t_s = 0.0;
  PowerSetpoint sp;  // per phase, W / var (validated against the rating by the controller)
  std::string where;          // "file:line:col" of its [[setpoint]] table, for messages
};

struct GridEvent {
  double t_s = 0.0;
  std::array<bool, 3> phases{};           // which phases
  bool clear = false;                      // back to nominal amplitude and frequency
  std::optional<double> residual_pu;       // amplitude as pu of nominal (sag / fault)
  std::optional<double> phase_jump_deg;    // relative phase jump
  std::optional<double> frequency_hz;      // new frequency
  double ramp_s = 0.0;                     // linear ramp for all of the above
  std::string label;                       // "sag a to 0.1 pu", for reports
};

struct Window {
  std::string name;
  double t0_s = 0.0, t1_s = 0.0;
};

struct Scenario {
  std::string name, description, file;
  double duration_s = 0.0;
  std::string default_controller;          // hint for reports ("svoc" if absent)
  LoadSpec load;
  PowerSetpoint initial;          // setpoint at t = 0
  std::string initial_where;               // "file:line:col" of [initial]
  std::vector<SetpointEvent> setpoints;    // time-sorted
  std::vector<GridEvent> grid;             // time-sorted
  std::vector<Window> windows;
  std::vector<Criterion> acceptance;       // [acceptance] (acceptance.hpp), in file order
};

// The file's own rules (format, ranges, limits, the name). Throws config::ConfigError.
Scenario LoadScenario(const std::string& path);
// The setpoint keys of [initial] / [[setpoint]] (p_total_w, q_total_var or p_w, q_var) of a table;
// the caller Finish()es the table.
PowerSetpoint ReadSetpoint(config::TableReader& t);
Scenario ParseScenario(const std::string& text, const std::string& name);
// LoadScenario, then everything a run with this controller would refuse (CheckScenarioFits). Every
// program that runs a scenario loads it this way, so --check refuses what the run would.
Scenario LoadScenario(const std::string& path, const control::ControllerParams& cp);
// [initial] and every [[setpoint]] within the rating (control::ValidateSetpoint); throws
// config::ConfigError naming the table's file:line.
void CheckScenarioFits(const Scenario& sc, const control::ControllerParams& cp);

// "a", "bc", "abc", ... -> flags; false if malformed (empty, repeated, or not in a/b/c).
bool ParsePhases(const std::string& s, std::array<bool, 3>* out);
std::string PhasesName(const std::array<bool, 3>& p);

}  // namespace svoc::sim
