// Run metrics of a scenario (definitions in README.md, "Metrics"):
// * one-cycle values per phase, at every sample, over the last N = round(1/(f_n Ts)) samples:
//     P  = mean(v_pcc * i_inv)                       (W)
//     Q  = mean(v_pcc(t - T/4) * i_inv(t))            (var; > 0 = lagging current delivered)
//     I  = sqrt(mean(i_inv^2))                        (A rms)
// * per named window and phase: mean P, mean Q, max one-cycle I; the frequency range (min/max of
//   the controller's oscillator frequency) over the window; the largest instantaneous |i_inv|;
// * per event (setpoint or grid): for each phase, the recovery time of P to within +-5 % of its
//   setpoint (floor 1 W), i.e. the time from the event after which P stays in the band until the
//   next event or the end; null if it never does (or only in the last cycle before the next event);
// * per fault event (a grid event that sets residual_pu or a phase jump): the symmetrical components
//   of the PCC voltage and the inverter current from one-cycle DFTs at the nominal frequency (see
//   SequenceMetrics), for the grid-code report.
// The one-cycle series are kept sample by sample so that acceptance criteria (acceptance.hpp) can be
// judged at every one-cycle value (verdicts.hpp).
// NOT real-time safe: keeps the one-cycle series in memory.
#pragma once

#include <array>
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "plant_hil/playback/cycle_meter.hpp"
#include "rt_app/control/types.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {

// kStartupS (scenario/acceptance.hpp): metrics "overall" start there too.

// Per fault event: sequence components averaged over [t0_s, t1_s) (from 3 cycles after the onset to
// the clearing or the next event), the pre-fault values averaged over [kStartupS, onset), and the
// response times. Generator convention (i_inv out of the inverter): reactive current
// iq = Im(V conj(I)) / |V| > 0 delivers reactive power (voltage support); the negative-sequence
// current's angle is arg(I-) - arg(V-) (a negative-sequence impedance X behind the PCC gives +90 deg).
struct SequenceMetrics {
  double t0_s = 0, t1_s = 0;
  double v_pos_pu = 0, v_neg_pu = 0;        // |V+|, |V-| in pu of the nominal phase voltage
  double v_pos_pre_pu = 0;
  double i_pos_a = 0, i_neg_a = 0;          // |I+|, |I-|, A rms
  double iq_pos_a = 0, id_pos_a = 0;        // reactive / active part of I+ (A rms)
  double iq_pos_pre_a = 0, i_neg_pre_a = 0;
  std::optional<double> i_neg_angle_deg;    // null when |V-| < 1 % of nominal (no negative sequence)
  // Time from the onset until |delta| first reaches 90 % of its final value (window mean minus
  // pre-fault), measured on the one-cycle DFT (so it includes the one-cycle window); null if the
  // change is below 0.1 A or never reaches 90 %.
  std::optional<double> iq_response_s, i_neg_response_s;
};

struct WindowMetrics {
  std::string name;
  double t0_s = 0, t1_s = 0;
  control::Abc p_mean_w{}, q_mean_var{}, i_rms_max_a{};
  control::Abc i_peak_max_a{};      // largest instantaneous |i_inv|
  double f_min_hz = 0, f_max_hz = 0;
};

struct EventMetrics {
  double t_s = 0;
  std::string kind;   // "setpoint" or "grid"
  std::string label;
  control::Abc p_ref_w{};
  std::array<std::optional<double>, 3> recovery_s{};
  std::optional<SequenceMetrics> sequence;  // fault events only
};

struct RunMetrics {
  std::vector<WindowMetrics> windows;
  std::vector<EventMetrics> events;
  control::Abc i_rms_max_a{};       // whole run, after the start-up ramp (t >= 0.3 s)
  double i_inst_max_a = 0.0;        // largest instantaneous |i_inv| after start-up
  double f_min_hz = 0, f_max_hz = 0;  // after start-up
  const WindowMetrics* Window(const std::string& name) const;
};

// One sample for the accumulator.
struct MetricsSample {
  double t_s = 0.0;
  control::Abc v_pcc_v{}, i_inv_a{};
  double f_hz = 0.0;                    // the controller's (positive-sequence) oscillator frequency
  double f_grid_hz = 0.0;               // the grid emulator's frequency (GridReference)
  control::Abc p_ref_w{}, q_ref_var{};  // setpoint targets in force
};

// P inside +-band_pct % of its reference (floor floor_w) from some sample of [a, b) on: the time from
// `event` (a sample index <= a) to the first sample after the last one outside the band; 0 if none is
// outside; nullopt if the last one outside is within the last cycle before b (never recovered).
std::optional<double> RecoveryTime(const std::vector<control::Abc>& p, const std::vector<control::Abc>& p_ref,
                                   int phase, std::size_t event, std::size_t a, std::size_t b,
                                   double band_pct, double floor_w, std::size_t cycle, double ts_s);

class MetricsAccumulator {
 public:
  MetricsAccumulator(const Scenario& sc, double ts_s, double f_n_hz, double v_n_rms);
  void Add(const MetricsSample& s);
  // One sample without Q* and grid frequency (Q* = 0, grid at nominal frequency).
  void Add(double t_s, const control::Abc& v, const control::Abc& i, double f_hz,
           const control::Abc& p_ref_w);
  const CycleMeter& meter() const { return meter_; }
  RunMetrics Finish() const;
  double ts_s() const { return ts_; }
  double f_n_hz() const { return f_n_; }
  double v_n_rms() const { return v_n_; }
  const Scenario& scenario() const { return sc_; }
  // Sample index of time t (clamped to [0, size]).
  std::size_t Index(double t_s) const;

  // The series, sample by sample (one-cycle values unless said otherwise).
  const std::vector<double>& t_s() const { return t_; }
  const std::vector<control::Abc>& p_w() const { return p_; }
  const std::vector<control::Abc>& q_var() const { return q_; }
  const std::vector<control::Abc>& i_rms_a() const { return irms_; }
  const std::vector<control::Abc>& v_rms_v() const { return vrms_; }
  const std::vector<control::Abc>& i_abs_a() const { return i_abs_; }   // instantaneous |i_inv|
  const std::vector<control::Abc>& p_ref_w() const { return p_ref_; }   // instantaneous target
  const std::vector<control::Abc>& q_ref_var() const { return q_ref_; }
  const std::vector<double>& f_hz() const { return f_; }                // instantaneous
  const std::vector<double>& f_cycle_hz() const { return f1c_; }        // one-cycle mean
  const std::vector<double>& f_grid_hz() const { return fg_; }
  const std::vector<SequenceSample>& sequences() const { return seq_; }

 private:
  SequenceMetrics Sequence(std::size_t on, std::size_t a, std::size_t b) const;
  const Scenario& sc_;
  double ts_, f_n_, v_n_;
  CycleMeter meter_;
  std::vector<double> t_, f_, f1c_, fg_, f_ring_;
  double f_sum_ = 0.0;
  std::vector<control::Abc> p_, q_, irms_, vrms_, p_ref_, q_ref_, i_abs_;
  std::vector<SequenceSample> seq_;
  double i_inst_max_ = 0.0;
};

}  // namespace svoc::sim
