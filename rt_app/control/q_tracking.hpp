// Q* tracking: a slow per-phase trim of the S-VOC's reference amplitude (docs/CONTROL_DESIGN.md
// section 7).
//
// The oscillators' Q-V droop (eqs. 1-10) answers a reactive-current error with an amplitude change;
// through a stiff grid that leaves Q well short of Q* (Q = Q* / (1 + X / (E d)) for a droop d in V/var:
// 38 % at the shipped values) and an offset at Q* = 0 (the PCC capacitance's current). So each phase's
// reference is scaled by (1 + trim_x) with
//   d trim_x / dt = k_q (Q*_x - Q_x) / S_phase,   |trim_x| <= trim_max_pu,
// Q_x the phase's measured Q at the PCC (1/2 Im(v_pcc conj(i_inv)), from the QSGs), active only while
// the phase's PCC amplitude is within +-band_pu of nominal: outside the band (a sag, a swell) the trim
// HOLDS, and the droop's voltage support (the paper's Fig. 10) stays. A faulty phase takes the mean of
// the healthy phases' trims, so that a Q* change during the fault leaves no mismatch at the clearing;
// with every phase faulty all trims hold. The trim also HOLDS while the phase's current limiter acts
// and for limit_hold_s after it releases: a current-limited phase is not voltage-controlled, its Q is
// what the limiter leaves (a 2.5 Hz frequency step: -160 var for ~170 ms), so integrating it would wind
// the trim up by what the limiter, not the steady state, asks for (+100 var left at the release,
// unwound at the trim's own ~150 ms). The hold lets the power loop and the Q-V droop settle first.
// The caller divides the setpoints it gives eq. (17) by
// (1 + trim_x), so that i* still delivers P*, Q* at the trimmed reference.
// Inputs per sample: PCC amplitudes (V peak), measured Q (var), Q* (var), faulty flags, limiter flags.
// Output: trim_x (pu). Starts at zero. Real-time safe: noexcept, allocation-free.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "rt_app/control/params.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

class QTracking {
 public:
  QTracking() = default;
  QTracking(const QTrackingParams& p, double v_n_rms, double s_phase_va, double ts_s) noexcept
      : gain_(ts_s * p.k_q / s_phase_va),
        v_pk_(kSqrt2 * v_n_rms),
        band_v_(p.band_pu * kSqrt2 * v_n_rms),
        max_(p.trim_max_pu),
        n_hold_(static_cast<std::uint32_t>(std::lround(p.limit_hold_s / ts_s))) {}

  const Abc& Step(const Abc& amplitude_v, const Abc& q_var, const Abc& q_set_var,
                  const std::array<bool, 3>& faulty, const std::array<bool, 3>& limiting) noexcept {
    double sum = 0.0;
    int n = 0;
    for (int x = 0; x < 3; ++x) {
      hold_[x] = limiting[x] ? n_hold_ + 1 : (hold_[x] > 0 ? hold_[x] - 1 : 0);
      if (faulty[x]) continue;
      if (hold_[x] == 0 && std::abs(amplitude_v[x] - v_pk_) <= band_v_) {
        trim_[x] = std::clamp(trim_[x] + gain_ * (q_set_var[x] - q_var[x]), -max_, max_);
      }
      sum += trim_[x];
      ++n;
    }
    for (int x = 0; x < 3; ++x) {
      if (faulty[x] && n > 0) trim_[x] = sum / n;
    }
    return trim_;
  }

  void Reset() noexcept {
    trim_ = {0.0, 0.0, 0.0};
    hold_ = {0, 0, 0};
  }
  const Abc& trim() const noexcept { return trim_; }

 private:
  double gain_ = 0.0, v_pk_ = 0.0, band_v_ = 0.0, max_ = 0.0;
  std::uint32_t n_hold_ = 0;
  std::array<std::uint32_t, 3> hold_{0, 0, 0};  // samples left to hold (limiter active or recently)
  Abc trim_{0.0, 0.0, 0.0};
};

}  // namespace svoc::control
