// Run metrics of a scenario (definitions in README.md, "Metrics"):
// * one-cycle values per phase, at every sample, over the last N = round(1/(f_n Ts)) samples:
//     P  = mean(v_pcc * i_inv)                       (W)
//     Q  = mean(v_pcc(t - T/4) * i_inv(t))            (var; > 0 = lagging current delivered)
//     I  = sqrt(mean(i_inv^2))                        (A rms)
// * per named window and phase: mean P, mean Q, max one-cycle I; the frequency range (min/max of
//   the controller's oscillator frequency) over the window; the largest instantaneous |i_inv|;
// * per event (setpoint or grid): for each phase, the recovery time of P to within +-5 % of its
//   setpoint (floor 1 W), i.e. the time from the event after which P stays in the band until the
//   next event or the end; null if it never does (or only in the last cycle before the next event).
// NOT real-time safe: keeps the one-cycle series in memory.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "control/types.hpp"
#include "sim/scenario.hpp"

namespace svoc::sim {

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
};

struct RunMetrics {
  std::vector<WindowMetrics> windows;
  std::vector<EventMetrics> events;
  control::Abc i_rms_max_a{};       // whole run, after the start-up ramp (t >= 0.3 s)
  double i_inst_max_a = 0.0;        // largest instantaneous |i_inv| after start-up
  double f_min_hz = 0, f_max_hz = 0;  // after start-up
  const WindowMetrics* Window(const std::string& name) const;
};

// One-cycle P, Q, I of three phases from samples of v and i.
class CycleMeter {
 public:
  CycleMeter(double ts_s, double f_n_hz);
  void Add(const control::Abc& v, const control::Abc& i);
  const control::Abc& p_w() const { return p_; }
  const control::Abc& q_var() const { return q_; }
  const control::Abc& i_rms_a() const { return irms_; }
  bool full() const { return count_ >= n_; }

 private:
  std::size_t n_, quarter_, count_ = 0, head_ = 0;
  std::vector<std::array<double, 3>> v_, pi_, qi_, ii_;  // ring buffers (v needs n + quarter)
  std::array<double, 3> sp_{}, sq_{}, si_{};
  control::Abc p_{}, q_{}, irms_{};
};

class MetricsAccumulator {
 public:
  MetricsAccumulator(const Scenario& sc, double ts_s, double f_n_hz);
  // One sample: t, measured v_pcc and i_inv, controller frequency, the setpoint target in force.
  void Add(double t_s, const control::Abc& v, const control::Abc& i, double f_hz,
           const control::Abc& p_ref_w);
  const CycleMeter& meter() const { return meter_; }
  RunMetrics Finish() const;

  // The one-cycle series, sample by sample (for tests and plots).
  const std::vector<double>& t_s() const { return t_; }
  const std::vector<control::Abc>& p_w() const { return p_; }
  const std::vector<control::Abc>& q_var() const { return q_; }
  const std::vector<control::Abc>& i_rms_a() const { return irms_; }

 private:
  const Scenario& sc_;
  double ts_;
  CycleMeter meter_;
  std::vector<double> t_, f_;
  std::vector<control::Abc> p_, q_, irms_, p_ref_, i_abs_;
  double i_inst_max_ = 0.0;
};

}  // namespace svoc::sim
