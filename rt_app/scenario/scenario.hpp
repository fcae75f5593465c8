// Scenario files (TOML) for the offline simulator, the HIL plant and svoc-fault: what happens when.
// The format is documented in scenarios/README.md. LoadScenario() checks everything before anything
// runs and throws config::ConfigError naming the file, line, key, value and allowed range.
// NOT real-time safe (start-up only); the runner consumes the parsed, time-sorted event list.
#pragma once

#include <array>
#include <cstdint>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rt_app/common/power_setpoint.hpp"
#include "rt_app/scenario/acceptance.hpp"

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

// ---- Microgrid scenarios (scenarios/README.md "Microgrid"): the N-branch plant, its breaker and
// load banks. Absent ([microgrid] not given): the single-inverter plant, as before.
struct PhaseLoad {         // one phase of a bus load bank: R + L behind a contactor
  bool enabled = false;
  double r_ohm = 0.0, l_h = 0.0;
};
using BankLoad = std::array<PhaseLoad, 3>;

struct MicrogridInverter {
  double rating_va = 1000.0;          // its controller's S_rated (and the base of sharing ratios)
  double line_r_ohm = 0.0, line_l_h = 0.0;  // line from its Cf to the bus (0, 0: none)
  // Its controller's line-drop compensation ([controller.island] ldc_r_ohm, ldc_l_h): the feeder
  // impedance as commissioned, absent: the parameter table's value.
  std::optional<double> ldc_r_ohm, ldc_l_h;
  std::optional<PowerSetpoint> initial;  // its setpoint at t = 0 (default: [initial])
  double start_s = 0.0;               // its controller starts (synchronises, then gates on) here
  std::string where;
};

enum class BreakerAction : std::uint8_t { kOpen, kClose, kReconnect };
const char* BreakerActionName(BreakerAction a);

struct BreakerEvent {
  double t_s = 0.0;
  BreakerAction action = BreakerAction::kOpen;
  bool forced = false;       // open: every pole at once (default: each at its current zero)
  bool resync = true;        // reconnect: ask the controllers to resynchronise to the grid first
  double timeout_s = 10.0;   // reconnect: refused if the sync check has not passed within this
  bool expect_closed = true; // reconnect: the outcome the scenario expects (closed / refused)
  std::string where;
};

struct LoadStepEvent {
  double t_s = 0.0;
  int bank = 0;                                  // 0-based
  std::array<std::optional<PhaseLoad>, 3> phase; // absent: that phase unchanged
  std::string where;
};

struct SyncCheckSpec {     // the ANSI 25 relay's settings (reconnect events)
  double max_df_hz = 0.1, max_dphi_deg = 10.0, max_dv_pct = 5.0;
  double hold_s = 0.02;    // all three inside their windows for this long before the close command
  // An operator's reconnection (svoc-fault reconnect, over LCM) asks the controllers to resynchronise
  // and waits this long for the check to hold hold_s before it is refused (a scenario's reconnect
  // event has its own timeout_s).
  double operator_timeout_s = 10.0;
};

struct MicrogridSpec {
  bool present = false;
  bool breaker_closed = true;          // at t = 0
  double bus_c_f = 0.0;
  std::vector<MicrogridInverter> inverters;  // 1..4
  std::vector<BankLoad> extra_loads;   // banks 2..4 at t = 0 (bank 1: [load] or the config's)
  SyncCheckSpec sync;
  std::vector<BreakerEvent> breaker;   // time-sorted
  std::vector<LoadStepEvent> load_steps;  // time-sorted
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
  MicrogridSpec microgrid;                 // [microgrid], [[breaker]], [[load_step]]
};

// [microgrid], [[breaker]] and [[load_step]] of a scenario file (microgrid_scenario.cpp); the
// caller Finish()es r. Throws config::ConfigError naming file:line, key, value and range.
void ParseMicrogrid(config::TableReader& r, Scenario* sc);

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

// The programs that drive one inverter (svoc-rt, svoc-plant, svoc-board-emu, svoc-log-report) refuse a
// microgrid scenario rather than run its first inverter alone: throws config::ConfigError naming it.
void RefuseMicrogrid(const Scenario& sc, const std::string& program);

// "a", "bc", "abc", ... -> flags; false if malformed (empty, repeated, or not in a/b/c).
bool ParsePhases(const std::string& s, std::array<bool, 3>* out);
std::string PhasesName(const std::array<bool, 3>& p);

}  // namespace svoc::sim
