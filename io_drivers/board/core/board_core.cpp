#include "io_drivers/board/core/board_core.hpp"

namespace svoc::board::core {

namespace {
inline float Abs(float x) noexcept { return x < 0.0f ? -x : x; }
}  // namespace

void BoardCore::Trip(Fault code, uint16_t bits) noexcept {
  const bool new_bits = (trip_bits_ | bits) != trip_bits_;
  trip_bits_ = static_cast<uint16_t>(trip_bits_ | bits);
  if (!new_bits) return;
  ++counters_.trips;
  latched_ = true;
  armed_ = false;
  saw_disable_ = false;
  fault_.code = code;
  fault_.status = static_cast<uint16_t>(status_ | bits | status::kTripLatched);
  fault_.sample = static_cast<uint32_t>(sample_);
  fault_pending_ = true;
  next_fault_repeat_ = sample_ + cfg_.fault_repeat_samples;
}

uint16_t BoardCore::BeginSample(uint64_t sample, const float i[3], float v_dc_v) noexcept {
  sample_ = sample;
  if (!watchdog_.armed()) watchdog_.Arm(sample);
  v_dc_v_ = v_dc_v;
  have_cmd_ = false;
  rejected_this_sample_ = false;
  // Hardware protections, evaluated on this sample's ADC values.
  const uint16_t oc_bits[3] = {status::kTripOcA, status::kTripOcB, status::kTripOcC};
  for (int k = 0; k < 3; ++k) {
    if (Abs(i[k]) > cfg_.trip_current_a) Trip(Fault::kOvercurrent, oc_bits[k]);
  }
  if (v_dc_v > cfg_.dc_overvoltage_v) Trip(Fault::kDcOvervoltage, status::kTripDcOv);
  if (sample - last_hb_sample_ > cfg_.hb_timeout_samples) Trip(Fault::kHbTimeout, status::kTripHbTimeout);
  uint16_t s = trip_bits_;
  if (v_dc_v < cfg_.dc_undervoltage_v) s = static_cast<uint16_t>(s | status::kTripDcUv);
  if (latched_) s = static_cast<uint16_t>(s | status::kTripLatched);
  if (missed_last_) s = static_cast<uint16_t>(s | status::kCmdMissed);
  // GATES_ENABLED / REF_SATURATED / CMD_REJECTED describe the previous EndSample (applied now).
  s = static_cast<uint16_t>(s | (status_ & (status::kGatesEnabled | status::kRefSaturated | status::kCmdRejected)));
  status_ = s;
  return s;
}

bool BoardCore::HeartbeatDue(Heartbeat* out) noexcept {
  if (sample_ < next_hb_tx_sample_) return false;
  out->state = state();
  // Once per heartbeat period: the 64-bit division is off the per-sample path.
  out->uptime_ms = static_cast<uint32_t>(sample_ * cfg_.sample_period_ns / 1000000u);
  out->rx_errors = rx_errors();
  next_hb_tx_sample_ = sample_ + cfg_.hb_period_samples;
  return true;
}

bool BoardCore::TakeFaultReport(FaultReport* out) noexcept {
  if (!fault_pending_) return false;
  fault_pending_ = false;
  *out = fault_;
  return true;
}

bool BoardCore::OnCommand(const Command& c) noexcept {
  const uint64_t mask = c.sample_bits >= 64 ? ~uint64_t{0} : ((uint64_t{1} << c.sample_bits) - 1);
  if ((static_cast<uint64_t>(c.sample) & mask) != (sample_ & mask) || have_cmd_) {
    ++counters_.commands_late;  // for another sample (late), or a second one for this sample
    rejected_this_sample_ = true;
    return false;
  }
  cmd_ = c;
  have_cmd_ = true;
  ++counters_.commands_ok;
  if (!c.gate_enable) saw_disable_ = true;  // the first half of the re-arm edge
  return true;
}

// A latched trip is cleared by a valid GATE_ENABLE 0 -> 1 edge once its causes are gone.
void BoardCore::Rearm() noexcept {
  if (!(latched_ && have_cmd_ && cmd_.gate_enable && saw_disable_)) return;
  const bool hb_fresh = hb_seen_ && sample_ - last_hb_sample_ <= cfg_.hb_timeout_samples;
  if (hb_fresh && !(v_dc_v_ > cfg_.dc_overvoltage_v)) {
    latched_ = false;
    trip_bits_ = 0;
    armed_ = true;
  }
}

// The reference in force against +-V_dc/2: the decision in float32, the value left as sent.
void BoardCore::ApplyReference() noexcept {
  const float half = 0.5f * v_dc_v_;
  const float inv_half = half > 1.0f ? 1.0f / half : 0.0f;
  bool sat = false;
  for (int k = 0; k < 3; ++k) {
    const int16_t raw = out_.ref_raw[k];
    int8_t c = 0;
    float m;  // modulation index of the leg
    if (out_.mode == RefMode::kModulation) {
      c = raw > kModulationRawMax ? int8_t{1} : raw < -kModulationRawMax ? int8_t{-1} : int8_t{0};
      m = static_cast<float>(raw) * kModulationPerLsb;
    } else {
      const float u = static_cast<float>(raw) * kVoltPerLsb;
      c = u > half ? int8_t{1} : u < -half ? int8_t{-1} : int8_t{0};
      m = u * inv_half;
    }
    if (c != 0) m = static_cast<float>(c);
    out_.clamp[k] = c;
    out_.duty[k] = 0.5f + 0.5f * (m > 1.0f ? 1.0f : m < -1.0f ? -1.0f : m);
    sat = sat || c != 0;
  }
  if (sat) ++counters_.saturated;
  status_ = static_cast<uint16_t>(sat ? status_ | status::kRefSaturated : status_);
}

const Output& BoardCore::EndSample() noexcept {
  if (have_cmd_) {
    watchdog_.OnCommand(sample_);
    missed_last_ = false;
    out_.have_ref = true;
    out_.mode = cmd_.mode;
    for (int k = 0; k < 3; ++k) out_.ref_raw[k] = cmd_.ref_raw[k];
  } else {
    ++counters_.missed;
    missed_last_ = true;
    if (watchdog_.Expired(sample_)) Trip(Fault::kCmdTimeout, status::kTripCmdTimeout);
  }
  Rearm();
  status_ = static_cast<uint16_t>(status_ & ~(status::kGatesEnabled | status::kRefSaturated | status::kCmdRejected));
  if (out_.have_ref) ApplyReference();
  // The gates follow the reference in force (held over a miss), if nothing forbids them.
  const bool last_enable = out_.have_ref && (have_cmd_ ? cmd_.gate_enable : last_gate_enable_);
  if (have_cmd_) last_gate_enable_ = cmd_.gate_enable;
  out_.gates_enabled = last_enable && gates_allowed();
  if (!out_.gates_enabled)
    for (float& d : out_.duty) d = 0.5f;
  if (out_.gates_enabled) status_ = static_cast<uint16_t>(status_ | status::kGatesEnabled);
  if (rejected_this_sample_) status_ = static_cast<uint16_t>(status_ | status::kCmdRejected);
  if (latched_ && sample_ >= next_fault_repeat_ && !fault_pending_) {
    fault_pending_ = true;
    fault_.status = status_;
    next_fault_repeat_ = sample_ + cfg_.fault_repeat_samples;
  }
  return out_;
}

State BoardCore::state() const noexcept {
  if (latched_) return State::kFault;
  return (status_ & status::kGatesEnabled) ? State::kRunning : State::kStandby;
}

}  // namespace svoc::board::core
