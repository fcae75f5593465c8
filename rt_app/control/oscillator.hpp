// Andronov-Hopf virtual oscillator, the building block of the S-VOC (eqs. 1-10).
//
// State w = w_alpha + j w_beta (V peak). Continuous-time model, turning COUNTER-clockwise (the
// printed (1)-(2) turn clockwise; with their current-feedback signs that is destabilising):
//   dw/dt = (xi/k_v^2) (2 Vn^2 - |w|^2) w + j wn w - j (k_v k_i / C) c
// i.e. dw_a/dt = .. - wn w_b + K c_b,  dw_b/dt = .. + wn w_a - K c_a  with K = k_v k_i / C (the
// printed feedback signs of (1)-(2) are kept). c is the feedback current (A): for the positive
// oscillator c = alpha-beta of i_f; for the negative and zero oscillators c is the analytic signal of
// phase a of that sequence, which is (1)-(2) run on the conjugated negative-sequence signal (this
// reproduces the printed signs of (3)-(4)).
// Steady-state droops (per phase, |w| ~ sqrt(2) Vn): an active-power excess dP (W) lowers the
// frequency by K dP / Vn^2 (rad/s); a reactive excess dQ (var) lowers the amplitude by
// K dQ / (xi/k_v^2 * (sqrt2 Vn)^3) (V peak). The limit cycle is |w| = sqrt(2) Vn at wn.
//
// Discretisation at Ts (Lie splitting): w <- (w + Ts * [amplitude and feedback terms]) * e^{j wn Ts}.
// The rotation is exact, so the free-running frequency is wn exactly and the amplitude settles on
// sqrt(2) Vn without the O(wn Ts) bias a forward-Euler rotation would add.
// Real-time safe: Step() is noexcept, allocation-free, O(1).
#pragma once

#include <cmath>

#include "rt_app/control/params.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

// The oscillator's parameters (xi, C) from its droops in grid-code units (% of nominal per 100 % of the
// per-phase rating S_phase), by the steady-state droops above (k_v, k_i as given):
//   K = k_v k_i / C = sync_droop/100 * omega_n * Vn^2 / S_phase      (P-f: omega shift of sync_droop % for S_phase)
//   xi = k_v^2 K S_phase / (q_v_droop/100 * 4 Vn^4)                  (Q-V: amplitude shift of q_v_droop % for S_phase)
inline OscillatorParams OscillatorFromDroops(double sync_droop_pct, double q_v_droop_pct, double k_v, double k_i,
                                             double v_n_rms, double f_n_hz, double s_phase_va) noexcept {
  const double v2 = v_n_rms * v_n_rms;
  const double k = sync_droop_pct / 100.0 * 2.0 * kPi * f_n_hz * v2 / s_phase_va;
  OscillatorParams p;
  p.k_v = k_v;
  p.k_i = k_i;
  p.c_f = k_v * k_i / k;
  p.xi = k_v * k_v * k * s_phase_va / (q_v_droop_pct / 100.0 * 4.0 * v2 * v2);
  return p;
}

class HopfOscillator {
 public:
  HopfOscillator() = default;
  HopfOscillator(const OscillatorParams& p, double v_n_rms, double omega_n_rad_s, double ts_s) noexcept
      : gamma_(p.xi / (p.k_v * p.k_v)),
        k_(p.k_v * p.k_i / p.c_f),
        v2_(2.0 * v_n_rms * v_n_rms),
        v_pk_(kSqrt2 * v_n_rms),
        omega_n_(omega_n_rad_s),
        ts_(ts_s),
        rot_(std::polar(1.0, omega_n_rad_s * ts_s)),
        w_(v_pk_, 0.0),
        omega_c_(omega_n_rad_s),
        omega_(omega_n_rad_s) {}

  void Reset(Complex w0) noexcept {
    w_ = w0;
    omega_c_ = omega_n_;
    rot_ = std::polar(1.0, omega_n_ * ts_);
    omega_ = omega_n_;
  }

  // Moves the free-running (centre) frequency to omega_c (rad/s); rot = e^{j omega_c Ts}, computed once
  // by the caller for all oscillators that share it.
  void SetCentre(double omega_c, Complex rot) noexcept {
    omega_c_ = omega_c;
    rot_ = rot;
  }

  // Advances one sample with feedback current c (A, analytic / alpha-beta).
  void Step(Complex c) noexcept {
    const double m2 = Norm2(w_);
    const Complex fb = Complex{0.0, -k_} * c;
    omega_ = m2 > 1e-12 ? omega_c_ + (std::conj(w_) * fb).imag() / m2 : omega_c_;
    w_ = (w_ + ts_ * (gamma_ * (v2_ - m2) * w_ + fb)) * rot_;
  }

  Complex state() const noexcept { return w_; }
  // Output of the negative- and zero-sequence oscillators, eqs. (5)-(6), (9)-(10) in analytic form:
  // the amplitude deviation from the limit cycle along the oscillator's direction.
  Complex deviation() const noexcept {
    const double m = Mag(w_);
    return m > 1e-9 ? (m - v_pk_) * (w_ / m) : Complex{0.0, 0.0};
  }
  double omega() const noexcept { return omega_; }  // instantaneous frequency of the last step, rad/s
  double gain_k() const noexcept { return k_; }

 private:
  double gamma_ = 0.0, k_ = 0.0, v2_ = 0.0, v_pk_ = 0.0, omega_n_ = 0.0, ts_ = 0.0;
  Complex rot_{1.0, 0.0};
  Complex w_{0.0, 0.0};
  double omega_c_ = 0.0;
  double omega_ = 0.0;
};

}  // namespace svoc::control
