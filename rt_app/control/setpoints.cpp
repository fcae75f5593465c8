#include "control/setpoints.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace svoc::control {

SetpointCheck ValidateSetpoint(const PowerSetpoint& sp, double s_rated_va) noexcept {
  const double limit = s_rated_va / 3.0;
  for (int x = 0; x < 3; ++x) {
    if (!std::isfinite(sp.p_w[x])) return {SetpointError::kNotFinite, x, false, sp.p_w[x], limit};
    if (!std::isfinite(sp.q_var[x])) return {SetpointError::kNotFinite, x, true, sp.q_var[x], limit};
  }
  for (int x = 0; x < 3; ++x) {
    const double s = std::hypot(sp.p_w[x], sp.q_var[x]);
    if (s > limit * (1.0 + 1e-12)) return {SetpointError::kOverRating, x, false, s, limit};
  }
  return {};
}

std::string Describe(const SetpointCheck& c) {
  if (c.ok()) return "setpoint accepted";
  std::ostringstream os;
  const char ph = static_cast<char>('a' + c.phase);
  if (c.error == SetpointError::kNotFinite) {
    os << "setpoint rejected: " << (c.is_q ? "Q*_" : "P*_") << ph << " = " << c.value
       << (c.is_q ? " var" : " W") << " is not finite";
  } else {
    os << "setpoint rejected: phase " << ph << " apparent power sqrt(P*^2 + Q*^2) = " << c.value
       << " VA exceeds the per-phase rating S_rated/3 = " << c.limit_va << " VA (allowed range [0, "
       << c.limit_va << "] VA per phase)";
  }
  return os.str();
}

void SetpointRamp::Step() noexcept {
  for (int x = 0; x < 3; ++x) {
    applied_.p_w[x] += std::clamp(target_.p_w[x] - applied_.p_w[x], -step_, step_);
    applied_.q_var[x] += std::clamp(target_.q_var[x] - applied_.q_var[x], -step_, step_);
  }
}

}  // namespace svoc::control
