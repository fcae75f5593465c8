// Islanded operation: resynchronisation of an island to the grid before the breaker recloses
// (docs/CONTROL_DESIGN.md section 12, [controller.island]).
//
// Islanded (the grid breaker's auxiliary contact reports it open), the S-VOC forms the island's
// voltage and frequency by itself and shares the load by its droops. To reconnect, the voltage across
// the open breaker must be brought inside a synchronism check's windows (slip, angle, amplitude).
// While a resynchronisation is requested, a power offset added to every phase's P* moves the
// island's frequency (through the steady-state droop m_d, rad/s per W) onto the grid's and its phase
// onto the grid's phase:
//   d off / dt = (d_omega + k_phase * d_phi) / (tau * m_d),   |off| <= max_pu * S_phase
// d_omega = omega_grid - omega_osc (rad/s), d_phi = arg(V+_grid / V+_pcc) (rad), both measured by the
// controller (the grid-side voltage of the breaker, its own PCC). With the droop's answer
// omega ~ omega_n + m_d (P* + off - P) this gives the island's phase the loop
//   s^2 + s / tau + k_phase / tau = 0     (tau = 0.2 s, k_phase = 2 1/s: omega_0 = 3.2 1/s, zeta = 0.79)
// Each inverter integrates the same measured errors in units of its own rating, so the offsets stay in
// proportion to the ratings and the island keeps its sharing while it resynchronises.
// Without a request the offset is held while islanded; grid-connected it returns to zero at the
// setpoint ramp rate (the reconnected inverter goes back to its own P*).
// Real-time safe: noexcept, allocation-free.
#pragma once

#include <algorithm>
#include <cmath>

#include "rt_app/control/params.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

class IslandResync {
 public:
  IslandResync() = default;
  // m_d: steady-state droop, rad/s per W per phase; s_phase_va: per-phase rating; ramp: W/s.
  IslandResync(const IslandParams& p, double m_d, double s_phase_va, double ramp_w_per_s, double ts_s) noexcept
      : gain_(ts_s / (p.resync_tau_s * m_d)),
        k_phase_(p.resync_k_phase),
        max_w_(p.resync_max_pu * s_phase_va),
        release_w_(ramp_w_per_s * ts_s) {}

  // One sample. islanded: breaker open; active: islanded, a resynchronisation requested and the grid
  // side measurable. Returns the offset (W per phase).
  double Step(bool islanded, bool active, double d_omega, double d_phi) noexcept {
    if (active) {
      off_ = std::clamp(off_ + gain_ * (d_omega + k_phase_ * d_phi), -max_w_, max_w_);
    } else if (!islanded) {
      off_ = off_ > 0.0 ? std::max(off_ - release_w_, 0.0) : std::min(off_ + release_w_, 0.0);
    }
    return off_;
  }
  void Reset() noexcept { off_ = 0.0; }
  double offset_w() const noexcept { return off_; }

 private:
  double gain_ = 0.0, k_phase_ = 0.0, max_w_ = 0.0, release_w_ = 0.0;
  double off_ = 0.0;
};

// The Q* trim's weight in the reference (q_tracking.hpp): 1 grid-connected; islanded it falls
// linearly to 0 over fade_s (the trim was set against the grid; in the island each inverter's trim
// would only move its amplitude away from the others' and circulate Q), and rises back to 1 over
// fade_s after the reconnection. Exactly 1 (Trim() returns the trim unchanged) while connected.
class TrimFade {
 public:
  TrimFade() = default;
  TrimFade(double fade_s, double ts_s) noexcept : rate_(fade_s > 0.0 ? ts_s / fade_s : 1.0) {}
  void Step(bool islanded) noexcept {
    w_ = islanded ? std::max(w_ - rate_, 0.0) : std::min(w_ + rate_, 1.0);
  }
  Abc Trim(const Abc& trim) const noexcept {
    if (w_ == 1.0) return trim;
    return {w_ * trim[0], w_ * trim[1], w_ * trim[2]};
  }
  void Reset() noexcept { w_ = 1.0; }
  double weight() const noexcept { return w_; }

 private:
  double rate_ = 1.0;
  double w_ = 1.0;
};

}  // namespace svoc::control
