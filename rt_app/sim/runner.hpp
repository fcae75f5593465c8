// In-process lock-step run of a scenario: controller and plant in one process on simulated time,
// one controller Step per 50 us plant step. The wiring is the one every mode shares (measurement ->
// controller -> command -> plant); only the transport differs in the HIL modes.
// NOT real-time safe (it is the offline simulator).
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>

#include "plant_hil/model/plant_types.hpp"
#include "rt_app/control/controller.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/sim/metrics.hpp"
#include "rt_app/sim/split_bench.hpp"
#include "rt_app/sim/verdicts.hpp"

namespace svoc::sim {

struct RunOptions {
  control::ControllerKind controller = control::ControllerKind::kSvoc;
  plant::PlantSolverKind solver = plant::PlantSolverKind::kArkode;
  std::string timeseries_csv;  // full-rate CSV path; empty = none
  int csv_decimate = 1;        // write every N-th sample
  // A microgrid run: inverter k's full-rate CSV in the single-inverter format (timeseries.csv's
  // columns, its branch as its controller sees it), path [k - 1]; empty = none. What a HIL run's
  // svoc-log-report --inverter k writes from that inverter's log, to compare them.
  std::vector<std::string> inverter_csv;
  std::string label;           // metrics.json "solver" field override (e.g. "hil-lcm, arkode")
  bool keep_trace = false;     // keep the one-cycle series in RunResult::trace
  double preroll_s = 0.3;      // plant alone (gates off) before t = 0, so the grid's LC transient has died
  const std::atomic<int>* stop = nullptr;  // non-zero (a signal number): stop after the present sample
  // The split control over a link model (split_bench.hpp); none = the per-sample mode (one controller
  // Step per sample, unchanged).
  std::optional<SplitLinkOptions> split;
};

struct Trace {                // one-cycle values at every sample (see metrics.hpp)
  std::vector<double> t_s;
  std::vector<control::Abc> p_w, q_var, i_rms_a;
};

struct RunResult {
  RunMetrics metrics;
  std::uint64_t steps = 0;
  double wall_s = 0.0;          // wall-clock time of the lock-step loop
  double realtime_factor = 0.0; // simulated seconds per wall second
  std::uint64_t rejected_setpoints = 0;
  std::vector<std::string> messages;  // rejected setpoints, solver errors
  bool completed = true;        // the run reached the scenario's end (no plant / solver failure, not interrupted)
  std::vector<TripRecord> trips;      // the controller's latched trip, if any
  std::vector<Verdict> verdicts;      // the scenario's acceptance (verdicts.hpp)
  bool ok = true;               // completed and every judged verdict passed (no unexpected trip)
  int interrupted_by = 0;       // the signal that stopped the run early (RunOptions::stop), 0 = ran to the end
  Trace trace;                  // filled if RunOptions::keep_trace
  std::optional<SplitStats> split;  // the link it ran over (RunOptions::split)
};

// Throws config::ConfigError if the scenario asks for something the plant cannot do, out::WriteError
// if the time series cannot be written (it is then not left at opt.timeseries_csv).
RunResult RunScenario(const Scenario& sc, const control::ControllerParams& cp,
                      const plant::PlantParams& pp, const RunOptions& opt);

// Judges a finished run: trips and verdicts into r, r->ok (verdicts.hpp).
void JudgeRun(const MetricsAccumulator& acc, const control::ControllerParams& cp, const std::string& controller,
              RunResult* r);

// One line per trip ("TRIP overcurrent trip: ...") and per failed judged verdict (FailureLine), in
// that order: what svoc-sim, svoc-log-report and svoc-envelope print on stderr.
std::vector<std::string> FailureLines(const RunResult& r);

// Exit codes of the programs that run or judge scenarios (documented in README "Exit codes").
inline constexpr int kExitOk = 0;          // everything ran and passed
inline constexpr int kExitIncomplete = 1;  // a run could not complete (plant / solver failure, short log, ...)
inline constexpr int kExitBadInput = 2;    // bad arguments, config, scenario or matrix: nothing ran
inline constexpr int kExitFailed = 3;      // ran, but failed its acceptance or tripped unexpectedly

// Writes metrics.json (see README "Metrics") whole or not at all; throws out::WriteError.
void WriteMetricsJson(const std::string& path, const Scenario& sc, const RunOptions& opt,
                      const RunResult& r);
// The same document as a string (svoc-envelope passes it between processes).
std::string MetricsJson(const Scenario& sc, const RunOptions& opt, const RunResult& r);

}  // namespace svoc::sim
