#include "rt_app/control/qsg.hpp"

#include <Eigen/LU>
#include <cmath>

namespace svoc::control {

Qsg::Qsg(double k, double k_dc, double ts_s, double omega_rad_s, double retune_rad_s) noexcept
    : k_(k), k_dc_(k_dc), ts_(ts_s), retune_(retune_rad_s) {
  Tune(omega_rad_s);
}

void Qsg::Tune(double omega_rad_s) noexcept {
  omega_ = omega_rad_s;
  const double w = omega_rad_s;
  Eigen::Matrix3d a;
  a << -k_ * w, -w, -k_ * w,  //
      w, 0.0, 0.0,            //
      -k_dc_ * w, 0.0, -k_dc_ * w;
  Eigen::Vector3d b(k_ * w, 0.0, k_dc_ * w);
  // Tustin with pre-warping: the effective step T' maps s = jw exactly onto z = e^{jwTs}.
  const double tp = 2.0 * std::tan(w * ts_ / 2.0) / w;
  const Eigen::Matrix3d eye = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d inv = (eye - a * (tp / 2.0)).inverse();
  m_ = inv * (eye + a * (tp / 2.0));
  g_ = inv * b * (tp / 2.0);
}

Complex Qsg::Step(double x, double omega_rad_s) noexcept {
  if (std::abs(omega_rad_s - omega_) > retune_) Tune(omega_rad_s);
  s_ = m_ * s_ + g_ * (x + prev_x_);
  prev_x_ = x;
  return output();
}

void Qsg::Reset() noexcept {
  s_.setZero();
  prev_x_ = 0.0;
}

}  // namespace svoc::control
