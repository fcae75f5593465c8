// Nested voltage and current loops of ONE phase (the paper's Fig. 5, which the paper leaves
// unspecified; this is our design, explained in docs/CONTROL_DESIGN.md).
//
//        v*  (S-VOC, analytic)                       i_ref (instantaneous)
//   ---> [ voltage loop: P on the instantaneous error  ----> [ current loop: P + PCC-voltage ] --> v_inv
//        |               I in the phase's sync frame  |      [ feed-forward, stationary frame ]
//        |               + capacitor feed-forward     |
//        |               magnitude limit sqrt2*Imax   |
//        |               back-calculation anti-windup ]
//
// Voltage loop (per phase, frame of the phase's own reference u = v*/|v*|, frame.hpp):
//   E_dq   = |v*| - V_pcc,dq                    (V*_q = 0, eq. 23; V_pcc,dq from the QSG, eq. 25)
//   I_tot  = kp_v E_dq + X + j w C_ff |v*|      (A peak, sync frame)
//   s      = min(1, sqrt2 Imax / |I_tot|)       (magnitude limit, direction kept)
//   i_ref  = s (kp_v (v*_x - v_pcc,x) + Re((X + j w C_ff |v*|) u))   (instantaneous, eq. 27)
//            then clamped to |i_ref| <= sqrt2 Imax as a backstop
//   dX/dt  = ki_v e^{-j rot} E_dq + k_aw (s - 1) I_tot               (integral + anti-windup)
// Why: the proportional part acts on the INSTANTANEOUS error, so it damps the LC(L) resonance
// (~560 Hz) far above the QSG's bandwidth; only the slow integral and the limiter use the QSG's
// synchronous-frame values. Seen from the inverter through a stiff grid the PCC is ~ j X_g (a +90 deg
// rotation): a plain integral gain then gives a badly damped pair of poles, so the integral action is
// rotated by -rot (default 75 deg), which leaves 15 deg of the plant's rotation. Under saturation the
// back-calculation term holds X near the limited value, and the limited current points along
// e^{-j rot} E_dq: a voltage deficit is met with (mostly) reactive current, the fault response grid
// codes ask for.
// Current loop: v_inv = v_pcc,x + kp_i (i_ref - i_inv,x), i.e. a P controller with PCC-voltage
// feed-forward. P in the synchronous frame equals P in the stationary frame, so it is evaluated on the
// instantaneous values (no QSG lag in the fast loop). No integrator: an inner integrator
// caused sustained oscillations under current limiting in an independent model of this system; the outer integral removes the
// small 50 Hz tracking error of the P loop.
// Real-time safe: noexcept, allocation-free.
#pragma once

#include <algorithm>
#include <cmath>

#include "rt_app/control/frame.hpp"
#include "rt_app/control/params.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

class VoltageRegulator {
 public:
  struct Result {
    Complex i_slow_dq;   // X + feed-forward (A peak, sync frame), before scaling
    Complex i_tot_dq;    // limited total reference in the sync frame (A peak)
    double scale;        // s in (0, 1]
    bool limiting;       // s < 1
  };

  VoltageRegulator() = default;
  VoltageRegulator(const LoopParams& p, double ts_s) noexcept
      : kp_(p.kp_v),
        ki_rot_(std::polar(p.ki_v, -p.ki_v_rotation_deg * kPi / 180.0)),
        k_aw_(p.k_aw),
        i_max_pk_(kSqrt2 * p.i_max_rms_a),
        ts_(ts_s) {}

  // e_dq: voltage error in the sync frame (V peak, from the QSG); i_ff_dq: feed-forward (A peak);
  // e_fast_dq: the same error with the INSTANTANEOUS measurement as its real part (what the
  // proportional path actually sees); the limit holds for the larger of the two magnitudes.
  Result Step(Complex e_dq, Complex i_ff_dq) noexcept { return Step(e_dq, i_ff_dq, e_dq); }
  Result Step(Complex e_dq, Complex i_ff_dq, Complex e_fast_dq) noexcept {
    const Complex slow = x_ + i_ff_dq;
    const Complex tot = kp_ * e_dq + slow;
    const double s = LimitScale(std::max(Mag(tot), Mag(kp_ * e_fast_dq + slow)));
    Integrate(e_dq, tot, s * tot);
    return {slow, s * tot, s, s < 1.0};
  }

  // For a regulator whose output is limited elsewhere (per phase, the baseline): the unlimited total
  // kp_v E + X + feed-forward, then Integrate() with what the limiter let through.
  Complex Total(Complex e_dq, Complex i_ff_dq) const noexcept { return kp_ * e_dq + x_ + i_ff_dq; }
  // Integral action plus back-calculation towards the limited total `i_lim_dq` (A peak, sync frame).
  void Integrate(Complex e_dq, Complex i_tot_dq, Complex i_lim_dq) noexcept {
    x_ += ts_ * (ki_rot_ * e_dq + k_aw_ * (i_lim_dq - i_tot_dq));
  }
  // s in (0, 1] that brings a current of magnitude `mag` (A peak) to the limit sqrt2 Imax.
  double LimitScale(double mag) const noexcept { return mag > i_max_pk_ ? i_max_pk_ / mag : 1.0; }

  void Reset(Complex x0 = {}) noexcept { x_ = x0; }
  // Replaces the integral gain and its rotation (the island's values, island.hpp); the integrator's
  // state is kept, so the reference is continuous through the change.
  void SetIntegral(double ki_v, double rotation_deg) noexcept { ki_rot_ = std::polar(ki_v, -rotation_deg * kPi / 180.0); }
  Complex integrator() const noexcept { return x_; }
  double i_max_pk() const noexcept { return i_max_pk_; }
  double kp() const noexcept { return kp_; }

 private:
  double kp_ = 0.0;
  Complex ki_rot_{0.0, 0.0};
  double k_aw_ = 0.0, i_max_pk_ = 0.0, ts_ = 0.0;
  Complex x_{0.0, 0.0};
};

// Instantaneous current reference of one phase from the regulator's result (see header comment).
inline double CurrentReference(const VoltageRegulator::Result& r, double kp_v, double v_err_inst,
                               Complex u, double i_max_pk) noexcept {
  const double i = r.scale * (kp_v * v_err_inst + ToInstant(r.i_slow_dq, u));
  return std::clamp(i, -i_max_pk, i_max_pk);
}

// Inner current loop: P control with PCC-voltage feed-forward (V).
inline double CurrentLoop(double i_ref_a, double i_meas_a, double v_pcc_v, double kp_i) noexcept {
  return v_pcc_v + kp_i * (i_ref_a - i_meas_a);
}

}  // namespace svoc::control
