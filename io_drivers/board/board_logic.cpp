#include "io_drivers/board/board_logic.hpp"

#include <cmath>

namespace svoc::board {

void BoardLogic::Trip(FaultCode code, std::uint16_t bits) noexcept {
  const bool new_bits = (trip_bits_ | bits) != trip_bits_;
  trip_bits_ = static_cast<std::uint16_t>(trip_bits_ | bits);
  if (!new_bits) return;
  ++stats_.trips;
  latched_ = true;
  armed_ = false;
  saw_disable_ = false;
  fault_ = FaultPayload{code, static_cast<std::uint16_t>(status_ | bits | status::kTripLatched),
                        static_cast<std::uint32_t>(sample_)};
  fault_pending_ = true;
  next_fault_repeat_s_ = now_s_ + cfg_.fault_repeat_s;
}

std::uint16_t BoardLogic::BeginSample(std::uint64_t sample, const std::array<double, 3>& i, double v_dc_v) noexcept {
  sample_ = sample;
  if (!cmd_watchdog_.armed()) cmd_watchdog_.Arm(sample);
  now_s_ = static_cast<double>(sample) * cfg_.sample_period_s;
  v_dc_v_ = v_dc_v;
  have_cmd_ = false;
  rejected_this_sample_ = false;
  // Hardware protections, evaluated on this sample's ADC values.
  const std::uint16_t oc_bits[3] = {status::kTripOcA, status::kTripOcB, status::kTripOcC};
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(i[static_cast<std::size_t>(k)]) > cfg_.trip_current_a) Trip(FaultCode::kOvercurrent, oc_bits[k]);
  }
  if (v_dc_v > cfg_.dc_overvoltage_v) Trip(FaultCode::kDcOvervoltage, status::kTripDcOv);
  // Heartbeat: measured from the first one (or from start-up).
  if (now_s_ - last_hb_s_ > cfg_.heartbeat_timeout_s) Trip(FaultCode::kHbTimeout, status::kTripHbTimeout);
  std::uint16_t s = trip_bits_;
  if (v_dc_v < cfg_.dc_undervoltage_v) s = static_cast<std::uint16_t>(s | status::kTripDcUv);
  if (latched_) s = static_cast<std::uint16_t>(s | status::kTripLatched);
  if (missed_last_) s = static_cast<std::uint16_t>(s | status::kCmdMissed);
  // GATES_ENABLED / REF_SATURATED describe what is being applied now (the previous EndSample).
  s = static_cast<std::uint16_t>(s | (status_ & (status::kGatesEnabled | status::kRefSaturated | status::kCmdRejected)));
  status_ = s;
  return s;
}

void BoardLogic::OnRejectedFrame() noexcept {
  ++stats_.frames_rejected;
  rejected_this_sample_ = true;
}

void BoardLogic::OnCommand(const CommandPayload& c) noexcept {
  const std::uint64_t mask = c.sample_bits >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << c.sample_bits) - 1);
  if ((static_cast<std::uint64_t>(c.sample) & mask) != (sample_ & mask) || have_cmd_) {
    ++stats_.commands_late;  // for another sample (late), or a second one for this sample
    rejected_this_sample_ = true;
    return;
  }
  cmd_ = c;
  have_cmd_ = true;
  ++stats_.commands_ok;
  // Re-arm: GATE_ENABLE 0 then 1 once the causes are gone.
  if (!c.gate_enable) saw_disable_ = true;
}

BoardOutput BoardLogic::EndSample() noexcept {
  BoardOutput out;
  if (have_cmd_) {
    cmd_watchdog_.OnCommand(sample_);
    missed_last_ = false;
    last_ = cmd_;
    have_last_ = true;
  } else {
    ++stats_.missed;
    missed_last_ = true;
    if (cmd_watchdog_.Expired(sample_)) Trip(FaultCode::kCmdTimeout, status::kTripCmdTimeout);
  }
  // Re-arm a latched trip: cause gone + a valid GATE_ENABLE 0 -> 1 edge.
  if (latched_ && have_cmd_ && cmd_.gate_enable && saw_disable_) {
    const bool hb_fresh = now_s_ - last_hb_s_ <= cfg_.heartbeat_timeout_s && hb_seen_;
    const bool dc_ok = v_dc_v_ <= cfg_.dc_overvoltage_v;
    if (hb_fresh && dc_ok) {
      latched_ = false;
      trip_bits_ = 0;
      armed_ = true;
    }
  }
  bool sat = false;
  if (have_last_) {
    const double half = v_dc_v_ / 2.0;
    for (std::size_t k = 0; k < 3; ++k) {
      double u = last_.mode == RefMode::kModulation ? last_.ref[k] * half : last_.ref[k];
      if (u > half) {
        u = half;
        sat = true;
      } else if (u < -half) {
        u = -half;
        sat = true;
      }
      out.u_leg_v[k] = u;
    }
  }
  if (sat) ++stats_.saturated;
  out.gates_enabled = have_last_ && last_.gate_enable && !latched_ && armed_ && v_dc_v_ >= cfg_.dc_undervoltage_v;
  std::uint16_t s = static_cast<std::uint16_t>(status_ & ~(status::kGatesEnabled | status::kRefSaturated | status::kCmdRejected));
  if (out.gates_enabled) s = static_cast<std::uint16_t>(s | status::kGatesEnabled);
  if (sat) s = static_cast<std::uint16_t>(s | status::kRefSaturated);
  if (rejected_this_sample_) s = static_cast<std::uint16_t>(s | status::kCmdRejected);
  status_ = s;
  if (latched_ && now_s_ >= next_fault_repeat_s_ && !fault_pending_) {
    fault_pending_ = true;
    fault_.status = status_;
    next_fault_repeat_s_ = now_s_ + cfg_.fault_repeat_s;
  }
  return out;
}

bool BoardLogic::TakeFaultReport(FaultPayload* out) noexcept {
  if (!fault_pending_) return false;
  fault_pending_ = false;
  *out = fault_;
  return true;
}

NodeState BoardLogic::state() const noexcept {
  if (latched_) return NodeState::kFault;
  return (status_ & status::kGatesEnabled) ? NodeState::kRunning : NodeState::kStandby;
}

}  // namespace svoc::board
