// In-process lock-step run of a microgrid scenario: N controllers (one per inverter branch, each with
// its own rating) against the N-branch plant (MicrogridScenarioPlant), one Step of every controller
// per 50 us plant step. Per inverter: the single-inverter metrics and verdicts (RunResult, judged
// against the scenario's [acceptance] with that inverter's rating and current limit); for the bus:
// per window the one-cycle rms voltage per phase, the frequency, the breaker state and the sharing
// ratios; per breaker and load-step event its outcome, the voltage recovery and the peak currents;
// the verdicts of the scenario's bus-level criteria (bus_v_band, bus_f_band, bus_v_recovery, p_share,
// q_share, breaker: scenarios/README.md), whose failures fail the run like an inverter's.
// NOT real-time safe (the offline simulator).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "plant_hil/model/plant_config.hpp"
#include "rt_app/control/controller.hpp"
#include "rt_app/scenario/inverter_controller.hpp"
#include "plant_hil/playback/microgrid_player.hpp"
#include "rt_app/sim/runner.hpp"

namespace svoc::sim {

struct BusWindowMetrics {
  std::string name;
  double t0_s = 0.0, t1_s = 0.0;
  control::Abc v_rms_min_v{}, v_rms_max_v{}, v_rms_mean_v{};  // one-cycle rms of the bus, per phase
  double f_min_hz = 0.0, f_max_hz = 0.0, f_mean_hz = 0.0;     // bus frequency (one-cycle, positive sequence)
  bool breaker_closed_start = true, breaker_closed_end = true;
  double breaker_closed_fraction = 1.0;
  std::vector<double> p_w, q_var;       // per inverter: mean P, Q (three phases) over the window
  std::vector<double> p_share, q_share; // per inverter: its fraction of the total P, Q
  std::vector<double> rating_share;     // per inverter: its fraction of the total rating
  std::vector<double> p_share_err_pct, q_share_err_pct;  // (share / rating share - 1) * 100
};

struct LoadStepMetrics {
  LoadStepRecord record;
  // From the step: the time after which every phase's one-cycle bus rms stays within +-5 % of
  // nominal until the next event or the end (0: never left it); null if it never does.
  std::optional<double> v_recovery_s;
  double v_min_pu = 0.0, v_max_pu = 0.0;  // one-cycle bus rms extremes from the step to the next event
};

struct BreakerMetrics {
  BreakerRecord record;
  std::vector<double> i_peak_after_a;  // per inverter: max |i_inv| over 1 s after the breaker operated
};

struct MicrogridRunResult {
  std::vector<RunResult> inverters;  // per inverter: metrics, trips, verdicts
  std::vector<double> rating_va;
  std::vector<BusWindowMetrics> windows;  // one per [[window]], and "run" (after the start-up)
  std::vector<Verdict> bus_verdicts;      // the bus-level criteria of [acceptance] (acceptance.hpp IsBusCheck)
  std::vector<BreakerMetrics> breaker;
  std::vector<LoadStepMetrics> load_steps;
  std::vector<std::uint64_t> limiting_samples;  // per inverter: samples with its current limiter active (t >= 0.3 s)
  std::vector<std::string> messages;
  std::vector<std::string> failures;  // failure lines (trips, verdicts, breaker outcomes), as svoc-sim prints
  std::uint64_t steps = 0;
  double wall_s = 0.0, realtime_factor = 0.0;
  bool completed = true, ok = true;
  int interrupted_by = 0;
};

// Throws config::ConfigError if the scenario asks for something the plant or the controllers cannot do.
MicrogridRunResult RunMicrogrid(const Scenario& sc, const control::ControllerParams& cp,
                                const plant::PlantConfig& pc, const RunOptions& opt);

std::string MicrogridMetricsJson(const Scenario& sc, const RunOptions& opt, const MicrogridRunResult& r);
void WriteMicrogridMetricsJson(const std::string& path, const Scenario& sc, const RunOptions& opt,
                               const MicrogridRunResult& r);

}  // namespace svoc::sim
