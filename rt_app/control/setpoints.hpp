// Power setpoints P*, Q* per phase: validation and the rate limiter that applies them.
// A setpoint is accepted only if every value is finite and each phase's apparent power
// sqrt(P^2 + Q^2) is within the per-phase rating S_rated / 3. A rejected setpoint changes nothing;
// the check result says which field failed and why (Describe() formats it, outside the RT path).
#pragma once

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "rt_app/common/power_setpoint.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

using svoc::PowerSetpoint;  // common/power_setpoint.hpp

enum class SetpointError : std::uint8_t { kOk = 0, kNotFinite = 1, kOverRating = 2 };

struct SetpointCheck {
  SetpointError error = SetpointError::kOk;
  int phase = -1;           // 0..2 for a..c, -1 when ok
  bool is_q = false;        // which field was not finite (P or Q)
  double value = 0.0;       // the offending value (|S| for kOverRating), W / var / VA
  double limit_va = 0.0;    // the per-phase rating, VA
  bool ok() const noexcept { return error == SetpointError::kOk; }
};

// Inline (header-only) so the programs that only check a scenario's setpoints against the rating
// (svoc-plant, svoc-board-emu, svoc-fault) apply the controller's rule without linking the controller.
inline SetpointCheck ValidateSetpoint(const PowerSetpoint& sp, double s_rated_va) noexcept {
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

// e.g. "setpoint rejected: P*_b = nan W is not finite" (NOT real-time safe: allocates).
inline std::string Describe(const SetpointCheck& c) {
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

// Moves the applied setpoint toward the target at a bounded rate (W/s and var/s per phase).
class SetpointRamp {
 public:
  SetpointRamp() = default;
  SetpointRamp(double rate_per_s, double ts_s) noexcept : step_(rate_per_s * ts_s) {}
  void SetTarget(const PowerSetpoint& sp) noexcept { target_ = sp; }
  void ResetApplied(const PowerSetpoint& sp) noexcept { applied_ = sp; }
  void Step() noexcept;
  const PowerSetpoint& target() const noexcept { return target_; }
  const PowerSetpoint& applied() const noexcept { return applied_; }

 private:
  double step_ = 0.0;
  PowerSetpoint target_{}, applied_{};
};

}  // namespace svoc::control
