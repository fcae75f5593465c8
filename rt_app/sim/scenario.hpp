// Scenario files (TOML) for the offline simulator, the HIL plant and svoc-fault: what happens when.
// The format is documented in scenarios/README.md. LoadScenario() checks everything before anything
// runs and throws config::ConfigError naming the file, line, key, value and allowed range.
// NOT real-time safe (start-up only); the runner consumes the parsed, time-sorted event list.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "control/setpoints.hpp"
#include "sim/acceptance.hpp"

namespace svoc::sim {

struct LoadSpec {          // RL load at the PCC, the same in every phase
  bool override_config = false;  // false: the plant's [plant] load_a/b/c are used as configured
  bool enabled = false;
  double r_ohm = 0.0;
  double l_h = 0.0;
};

struct SetpointEvent {
  double t_s = 0.0;
  control::PowerSetpoint sp;  // per phase, W / var (validated against the rating by the controller)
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
  control::PowerSetpoint initial;          // setpoint at t = 0
  std::vector<SetpointEvent> setpoints;    // time-sorted
  std::vector<GridEvent> grid;             // time-sorted
  std::vector<Window> windows;
  std::vector<Criterion> acceptance;       // [acceptance] (acceptance.hpp), in file order
};

Scenario LoadScenario(const std::string& path);
// The setpoint keys of [initial] / [[setpoint]] (p_total_w, q_total_var or p_w, q_var) of a table;
// the caller Finish()es the table.
control::PowerSetpoint ReadSetpoint(config::TableReader& t);
Scenario ParseScenario(const std::string& text, const std::string& name);

// "a", "bc", "abc", ... -> flags; false if malformed (empty, repeated, or not in a/b/c).
bool ParsePhases(const std::string& s, std::array<bool, 3>* out);
std::string PhasesName(const std::array<bool, 3>& p);

}  // namespace svoc::sim
