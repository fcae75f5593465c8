// P-f droop, power limit and the S-VOC's centre frequency (docs/CONTROL_DESIGN.md section 6).
//
// The Andronov-Hopf oscillators (oscillator.hpp) have an intrinsic P-f droop m_f = K/Vn^2 (rad/s per W,
// per phase) that is also the gain of their synchronising power loop: r = m_f dP/d(delta) = K/X_grid.
// A stiff m_f keeps that loop well damped next to the voltage loop but, alone, would make the
// steady-state droop stiff too (0.8 % at K = 19: a 1 Hz grid step asks for 2.5x the rating). So the
// steady-state droop is set separately, on a centre frequency omega_c that follows the oscillator:
//   oscillator   omega = omega_c + m_f (P*_eff - P)                     (rotation at omega_c, eqs. 1-10)
//   follower     d omega_c/dt = (omega - omega_c - m_f (P*_avg - P_model)) / tau_c,  held on request
//   model        d P_model/dt = r (P*_avg - P_model),    r = K / x_grid  (the fast loop's own answer)
//   droop        P*_eff,x = clamp(P*_x - (omega_c - omega_n) / m_d,  +-L_x),
//                m_d = droop_pct/100 * omega_n / S_phase,   L_x = max(p_limit_pu sqrt(S_phase^2 - Q*_x^2), |P*_x|)
// In steady state omega = omega_c = the grid's, so P = P*_eff: the droop m_d, capped at the rating.
// With droop_pct equal to the intrinsic droop the follower cancels out (omega = omega_n + m_f (P* - P),
// the paper's oscillator). The model term removes the follower's answer to the controller's OWN
// setpoint changes (without it a P* step would move omega_c and overshoot); a grid frequency change
// is not in the model and is followed. Linearised on a stiff grid (state delta, omega_c; rho = m_f/m_d):
// characteristic polynomial s^2 + (r + rho/tau_c) s + r/tau_c, stable for every tau_c > 0.
//
// Inputs (per sample): the oscillator's frequency omega (rad/s) and the mean P* it was given (W);
// `hold` freezes omega_c (every phase faulty, or a weak PCC: the power error then says nothing about
// the grid). Outputs: EffectiveP(), omega_c and rot = e^{j omega_c Ts} for SvocReference::SetCentre.
// omega_c stays within [f_min, f_max] (the frequency protection's range). Starts at omega_n.
// Real-time safe: noexcept, allocation-free (one sin/cos per update).
#pragma once

#include <algorithm>
#include <cmath>

#include "rt_app/control/params.hpp"
#include "rt_app/control/setpoints.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

class FrequencyControl {
 public:
  FrequencyControl() = default;
  // k_sync: the oscillators' K = k_v k_i / C (V/(A s)); s_phase_va: rating per phase (VA).
  FrequencyControl(const FrequencyParams& p, double k_sync, double v_n_rms, double f_n_hz, double s_phase_va,
                   double f_min_hz, double f_max_hz, double ts_s) noexcept
      : omega_n_(2.0 * kPi * f_n_hz),
        m_fast_(k_sync / (v_n_rms * v_n_rms)),
        w_per_rad_s_(s_phase_va / (p.droop_pct / 100.0 * 2.0 * kPi * f_n_hz)),
        s_phase_(s_phase_va),
        p_limit_pu_(p.p_limit_pu),
        r_model_(p.x_grid_ohm > 0.0 ? k_sync / p.x_grid_ohm : 0.0),
        follow_(ts_s / p.tau_c_s),
        ts_(ts_s),
        omega_min_(2.0 * kPi * f_min_hz),
        omega_max_(2.0 * kPi * f_max_hz) {
    Reset();
  }

  void Reset() noexcept {
    omega_c_ = omega_n_;
    p_model_ = 0.0;
    rot_ = std::polar(1.0, omega_c_ * ts_);
  }

  // P*_eff per phase (W) for the applied setpoint.
  Abc EffectiveP(const PowerSetpoint& sp) const noexcept {
    Abc p{};
    const double droop = (omega_c_ - omega_n_) * w_per_rad_s_;
    for (int x = 0; x < 3; ++x) {
      const double headroom = std::sqrt(std::max(s_phase_ * s_phase_ - sp.q_var[x] * sp.q_var[x], 0.0));
      const double lim = std::max(p_limit_pu_ * headroom, std::abs(sp.p_w[x]));
      p[x] = std::clamp(sp.p_w[x] - droop, -lim, lim);
    }
    return p;
  }

  // One sample after the oscillators have stepped: their frequency omega (rad/s) and the mean of the
  // P* they were given (W).
  void Update(double omega_rad_s, double p_avg_w, bool hold) noexcept {
    p_model_ += ts_ * r_model_ * (p_avg_w - p_model_);
    if (hold) return;
    const double expected = m_fast_ * (p_avg_w - p_model_);
    omega_c_ = std::clamp(omega_c_ + follow_ * (omega_rad_s - omega_c_ - expected), omega_min_, omega_max_);
    rot_ = std::polar(1.0, omega_c_ * ts_);
  }

  double omega_c() const noexcept { return omega_c_; }
  Complex rotation() const noexcept { return rot_; }

 private:
  double omega_n_ = 0.0, m_fast_ = 0.0, w_per_rad_s_ = 0.0, s_phase_ = 0.0, p_limit_pu_ = 0.0;
  double r_model_ = 0.0, follow_ = 0.0, ts_ = 0.0, omega_min_ = 0.0, omega_max_ = 0.0;
  double omega_c_ = 0.0, p_model_ = 0.0;
  Complex rot_{1.0, 0.0};
};

}  // namespace svoc::control
