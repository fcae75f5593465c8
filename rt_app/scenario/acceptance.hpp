// Acceptance criteria of a scenario or a test matrix: the [acceptance] table (format and every check
// in scenarios/README.md, "Acceptance"). Each criterion is named (its key in [acceptance]), says what
// is checked (check = "p_band", "i_rms_max", ...), where (a named [[window]] or a window anchored on
// the scenario's events: every fault, every clearing, every setpoint change, every frequency event,
// the pre-event window or the whole run), on which phases (a set, or the phases faulty / healthy at
// the window's start) and the limit. verdicts.hpp judges them against a run.
//
// Criteria are parsed and checked completely at load (ParseAcceptance, ValidateAcceptance): unknown
// keys, out-of-range limits, windows that do not exist or are empty for this scenario are
// config::ConfigError naming the file, line, key, value and allowed range.
// NOT real-time safe (start-up and post-processing only).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace svoc::config {
class TableReader;
}

namespace svoc::sim {

struct Scenario;

// Synchronisation and setpoint ramp-in from zero: metrics "overall" and the acceptance windows
// "run" and "pre" start here.
inline constexpr double kStartupS = 0.3;

enum class CheckKind {
  kPBand,       // one-cycle P within +-band of P* (or ref_w)
  kQBand,       // one-cycle Q within +-band_var of Q* (or ref_var), optionally only while |V/Vn - 1| <= v_within_pct
  kIRmsMax,     // one-cycle rms current <= limit
  kIPeakMax,    // instantaneous |i_inv| <= limit
  kRecovery,    // P back within +-band_pct of P* within max_s of the window's start, and staying there
  kFBand,       // one-cycle mean oscillator frequency within f_n +- max_dev_hz
  kSync,        // |one-cycle mean oscillator frequency - grid frequency| <= max_hz
  kPVariation,  // max - min of the one-cycle P <= max_w
  kRating,      // one-cycle apparent power S = sqrt(P^2 + Q^2) (>= |P|) <= (1 + margin_pct/100) * S_rated / 3
  kQChange,     // mean Q(window) - mean Q(reference window): >= min_var, or |.| <= max_abs_var
  kPChange,     // |mean P(window) - mean P(reference)| <= max_abs_pct % of mean P(reference)
  kQMean,       // mean Q(window) >= min_var
  kPDeviation,  // comparisons: the worst phase's |mean P - P*| > min_pct % of P* (the controller deviates)
  kPLoss,       // comparisons: the phases together deliver less than (100 - min_pct) % of their P*
  kOvershoot,   // after a setpoint step: (peak - P1) / (P1 - P0) <= max_pct %
  kTrip,        // expect = "none" (default rule for every run), "any" or a trip cause
};
const char* CheckName(CheckKind k);

enum class Anchor { kWindow, kRun, kPre, kFault, kClear, kSetpoint, kFrequency };
const char* AnchorName(Anchor a);
enum class PhaseSelect { kSet, kFaulty, kHealthy };
enum class Statistic { kEachCycle, kMean };
enum class LimitScale { kAbsolute, kImax, kImaxPeak };  // limit in its unit, x Imax, x sqrt2 Imax

struct Criterion {
  std::string name, label;
  std::string where;  // "file:line:col" of its table, for errors found after parsing
  CheckKind check = CheckKind::kTrip;
  // Where: a named window, or windows anchored on events (see scenarios/README.md).
  Anchor anchor = Anchor::kRun;
  std::string window;                 // Anchor::kWindow
  double from_s = 0.0, to_s = 0.0;    // offsets of the anchored window's start / end
  bool until_next = false;            // fault windows: end at the next event instead of the clearing
  PhaseSelect phase_select = PhaseSelect::kSet;
  std::array<bool, 3> phases{true, true, true};
  Statistic statistic = Statistic::kEachCycle;
  // Applicability.
  std::vector<std::string> controllers;   // empty: every controller
  std::vector<std::string> families;      // test matrices only; empty: every family
  std::optional<double> jump_below_deg;    // only where the active faults' |phase jump| < this
  std::optional<double> jump_at_least_deg; // only where it is >= this
  bool report_only = false;               // reported, never fails the run
  // Limit (meaning per check, see CheckKind) and its options.
  double limit = 0.0;
  LimitScale scale = LimitScale::kAbsolute;
  bool relative = false;                  // p_band: band in % of |P*| (else W)
  double band_pct = 5.0;                  // recovery band
  std::optional<double> ref_value;        // p_band ref_w / q_band ref_var instead of the setpoint
  std::optional<double> v_within_pct;     // q_band: judge only while the PCC voltage is in this band
  std::string reference;                  // q_change / p_change: the reference window
  bool at_least = false;                  // q_change: min_var (else max_abs_var)
  std::string expect = "none";            // trip: "none", "any" or a trip cause name
};

// One window instance of a criterion in one scenario.
struct WindowInstance {
  std::string label;                 // "fault#1", "clear#2", a window name, "run", "pre"
  double event_t_s = 0.0;            // the anchor event's time (window start for named windows)
  double t0_s = 0.0, t1_s = 0.0;     // [t0, t1)
  std::array<bool, 3> faulty{};      // phases under a fault at t0
  double jump_abs_deg = 0.0;         // largest |phase jump| of the faults active at t0 (or the anchor fault)
  std::array<bool, 3> phases{};      // the phases judged (after the phase selection)
};

struct AcceptanceOptions {
  bool allow_families = false;  // test matrices: criteria may name the families they apply to
};

// Parses the [acceptance] table. Every key is checked; errors are config::ConfigError.
std::vector<Criterion> ParseAcceptance(config::TableReader& acceptance, const AcceptanceOptions& opt = {});
// The windows of a criterion in a scenario (empty if the criterion applies nowhere there).
std::vector<WindowInstance> ResolveWindows(const Criterion& c, const Scenario& sc);
// Throws config::ConfigError (prefixed with the criterion's location) if a criterion refers to a
// window or an event kind the scenario does not have, or one of its windows is empty.
void ValidateAcceptance(const Scenario& sc, const std::vector<Criterion>& criteria);
// The trip causes a trip criterion may expect (common/names.hpp kTripCauses but "none"), plus "any".
std::vector<std::string> TripCauseNames();

}  // namespace svoc::sim
