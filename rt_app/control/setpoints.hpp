// Power setpoints P*, Q* per phase: validation and the rate limiter that applies them.
// A setpoint is accepted only if every value is finite and each phase's apparent power
// sqrt(P^2 + Q^2) is within the per-phase rating S_rated / 3. A rejected setpoint changes nothing;
// the check result says which field failed and why (Describe() formats it, outside the RT path).
#pragma once

#include <cstdint>
#include <string>

#include "control/types.hpp"

namespace svoc::control {

struct PowerSetpoint {
  Abc p_w{0.0, 0.0, 0.0};    // P*_x per phase, W
  Abc q_var{0.0, 0.0, 0.0};  // Q*_x per phase, var
  // Total three-phase setpoint, split equally over the phases.
  static PowerSetpoint Total(double p_total_w, double q_total_var) noexcept {
    return {{p_total_w / 3, p_total_w / 3, p_total_w / 3}, {q_total_var / 3, q_total_var / 3, q_total_var / 3}};
  }
};

enum class SetpointError : std::uint8_t { kOk = 0, kNotFinite = 1, kOverRating = 2 };

struct SetpointCheck {
  SetpointError error = SetpointError::kOk;
  int phase = -1;           // 0..2 for a..c, -1 when ok
  bool is_q = false;        // which field was not finite (P or Q)
  double value = 0.0;       // the offending value (|S| for kOverRating), W / var / VA
  double limit_va = 0.0;    // the per-phase rating, VA
  bool ok() const noexcept { return error == SetpointError::kOk; }
};

SetpointCheck ValidateSetpoint(const PowerSetpoint& sp, double s_rated_va) noexcept;
// e.g. "setpoint rejected: P*_b = nan W is not finite" (NOT real-time safe: allocates).
std::string Describe(const SetpointCheck& c);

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
