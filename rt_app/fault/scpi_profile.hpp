// SCPI vendor profiles (config/scpi/*.toml): command templates per operation, the expected *IDN?
// pattern and the line terminator; and the compiler that turns a Plan into the exact lines sent.
//
// Each operation [ops.<name>] has `manual` (the manual section the template follows) and up to three
// arrays of line templates: `before` (once), `per_phase` (for each phase concerned, {phase} = the
// profile's phase id) and `after` (once). Placeholders are {name}; the profile is rejected at load if
// a template uses a placeholder that does not exist in its scope. See docs/FAULT_TOOL.md.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "rt_app/fault/plan.hpp"

namespace svoc::fault {

struct ScpiOp {
  bool present = false;
  std::string manual;
  std::vector<std::string> before, per_phase, after;
};

struct ScpiProfile {
  std::string file, name, vendor, manual;
  std::string idn_pattern;           // ECMAScript regex, searched case-insensitively in the *IDN? reply
  std::string terminator = "\n";
  std::array<std::string, 3> phase_ids{"1", "2", "3"};
  std::string identify = "*IDN?";
  std::string sync_query;            // e.g. "*OPC?" after every step (empty: none)
  std::string sync_reply = "1";
  double min_dwell_s = 0.001;        // shortest list point / segment
  int program = 1;                   // program/list number, {program}
  bool pulse_all_phases = false;     // the LIST covers all three phases (healthy ones at nominal)
  std::string pulse_segment;         // per point, joined into {segments}
  std::string pulse_segment_join = ",";
  ScpiOp status, step, pulse, frequency, phase_jump, abort, restore;
};

// Throws config::ConfigError naming the file, line and key.
ScpiProfile LoadProfile(const std::string& path);

struct ScpiStep {
  double t_s = 0.0;              // when to send, relative to the plan's start
  std::string label;
  std::vector<std::string> lines;  // without terminator
  double busy_s = 0.0;           // the source runs a transient for this long after the step
};

// Every amplitude deviation (from leaving nominal until every phase is back, amplitude-only events) is
// compiled into ONE transient on the source (the profile's pulse: a LIST / program segments), so the
// source's own timer ends it even if the host dies mid-plan; an open-ended one (the bench allows it)
// is closed by the source after open_hold_s (the bench's max_duration_s; 0: an immediate step that
// only `clear` ends). Frequency / phase changes, and deviations the source cannot time (a ramp
// overlapping the next event, a hold shorter than min_dwell_s), are immediate settings.
// Throws InputError (exit 2) for what the profile cannot do (phase jump, per-phase frequency, ramps).
std::vector<ScpiStep> CompileScpi(const ScpiProfile& p, const Plan& plan, double v_nom, double f_nom,
                                  double open_hold_s = 0.0);
// abort + restore nominal on all phases (the recovery after an error mid-sequence).
std::vector<std::string> RestoreLines(const ScpiProfile& p, double v_nom, double f_nom);

// {key} substitution; throws InputError naming `where` if a key is not in `ctx`.
std::string Render(const std::string& tmpl, const std::map<std::string, std::string>& ctx, const std::string& where);

}  // namespace svoc::fault
