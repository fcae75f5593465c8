// A power setpoint P*, Q* per phase: what a scenario file, an operator command and the controller
// exchange. Plain data (no rule: control/setpoints.hpp validates and applies it), header-only, so the
// scenario model shares it with the controller without depending on it.
#pragma once

#include <array>

namespace svoc {

struct PowerSetpoint {
  std::array<double, 3> p_w{0.0, 0.0, 0.0};    // P*_x per phase, W
  std::array<double, 3> q_var{0.0, 0.0, 0.0};  // Q*_x per phase, var
  // Total three-phase setpoint, split equally over the phases.
  static PowerSetpoint Total(double p_total_w, double q_total_var) noexcept {
    return {{p_total_w / 3, p_total_w / 3, p_total_w / 3}, {q_total_var / 3, q_total_var / 3, q_total_var / 3}};
  }
};

}  // namespace svoc
