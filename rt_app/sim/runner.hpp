// In-process lock-step run of a scenario: controller and plant in one process on simulated time,
// one controller Step per 50 us plant step. The wiring is the one every mode shares (measurement ->
// controller -> command -> plant); only the transport differs in the HIL modes.
// NOT real-time safe (it is the offline simulator).
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "control/controller.hpp"
#include "model/plant_types.hpp"
#include "sim/metrics.hpp"
#include "sim/scenario.hpp"

namespace svoc::sim {

struct RunOptions {
  control::ControllerKind controller = control::ControllerKind::kSvoc;
  plant::PlantSolverKind solver = plant::PlantSolverKind::kArkode;
  std::string timeseries_csv;  // full-rate CSV path; empty = none
  int csv_decimate = 1;        // write every N-th sample
  std::string label;           // metrics.json "solver" field override (e.g. "hil-lcm, arkode")
  bool keep_trace = false;     // keep the one-cycle series in RunResult::trace
  double preroll_s = 0.3;      // plant alone (gates off) before t = 0, so the grid's LC transient has died
  const std::atomic<int>* stop = nullptr;  // non-zero (a signal number): stop after the present sample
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
  bool ok = true;
  int interrupted_by = 0;       // the signal that stopped the run early (RunOptions::stop), 0 = ran to the end
  Trace trace;                  // filled if RunOptions::keep_trace
};

// Throws config::ConfigError if the scenario asks for something the plant cannot do, out::WriteError
// if the time series cannot be written (it is then not left at opt.timeseries_csv).
RunResult RunScenario(const Scenario& sc, const control::ControllerParams& cp,
                      const plant::PlantParams& pp, const RunOptions& opt);

// Writes metrics.json (see README "Metrics") whole or not at all; throws out::WriteError.
void WriteMetricsJson(const std::string& path, const Scenario& sc, const RunOptions& opt,
                      const RunResult& r);

}  // namespace svoc::sim
