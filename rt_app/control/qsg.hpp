// Quadrature-signal generator for ONE measured single-phase signal (needed by eqs. 19-21, 25-26).
//
// A second-order generalised integrator (SOGI) with an added dc estimator (third state), so that a dc
// offset in the measurement leaks into NEITHER output (a plain SOGI passes dc into its quadrature
// output with gain k). Continuous-time model, input x, outputs x' (in phase), qx' (lagging 90 deg):
//   e    = x - x' - x_dc
//   dx'/dt   = k w e - w qx'
//   dqx'/dt  = w x'
//   dx_dc/dt = k_dc w e
// Transfer functions: x'/x = k w s^2/D(s), qx'/x = k w^2 s/D(s), both zero at dc;
// D(s) = s^3 + (k + k_dc) w s^2 + w^2 s + k_dc w^3.
// Discretised with the bilinear (Tustin) rule, pre-warped at w so the resonance is exact at w; the
// output at sample n uses the input at sample n (no added delay). w follows the caller's frequency
// (the S-VOC's): the discretisation is recomputed only when w moves by more than `retune_hz`.
//
// Inputs: x (A or V, instantaneous), w (rad/s). Output: analytic signal x' + j qx'. State: 3 doubles
// + previous input. Before the first input the outputs are zero; they settle within about 2 cycles
// (slowest time constant 7.7 ms for k = 1.2, k_dc = 0.3 at 50 Hz).
// Real-time safe: Step() is noexcept, allocation-free, O(1).
#pragma once

#include <Eigen/Core>

#include "rt_app/control/types.hpp"

namespace svoc::control {

class Qsg {
 public:
  Qsg() = default;
  Qsg(double k, double k_dc, double ts_s, double omega_rad_s, double retune_rad_s) noexcept;

  // Feeds one sample; returns the analytic signal x' + j qx'.
  Complex Step(double x, double omega_rad_s) noexcept;
  void Reset() noexcept;

  Complex output() const noexcept { return {s_(0), s_(1)}; }
  double dc() const noexcept { return s_(2); }
  double tuned_omega() const noexcept { return omega_; }

 private:
  void Tune(double omega_rad_s) noexcept;

  double k_ = 1.2, k_dc_ = 0.3, ts_ = 50e-6, retune_ = 1.0, omega_ = 0.0;
  Eigen::Matrix3d m_ = Eigen::Matrix3d::Zero();  // state transition
  Eigen::Vector3d g_ = Eigen::Vector3d::Zero();  // input gain applied to (x_n + x_{n+1})
  Eigen::Vector3d s_ = Eigen::Vector3d::Zero();  // [x', qx', x_dc]
  double prev_x_ = 0.0;
};

}  // namespace svoc::control
