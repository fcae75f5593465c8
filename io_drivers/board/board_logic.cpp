#include "io_drivers/board/board_logic.hpp"

#include <cmath>

namespace svoc::board {

namespace {
// The core's constants are the protocol's.
static_assert(core::status::kGatesEnabled == status::kGatesEnabled && core::status::kTripOcA == status::kTripOcA &&
              core::status::kTripOcB == status::kTripOcB && core::status::kTripOcC == status::kTripOcC &&
              core::status::kTripDcOv == status::kTripDcOv && core::status::kTripDcUv == status::kTripDcUv &&
              core::status::kTripCmdTimeout == status::kTripCmdTimeout &&
              core::status::kTripHbTimeout == status::kTripHbTimeout && core::status::kCmdMissed == status::kCmdMissed &&
              core::status::kCmdRejected == status::kCmdRejected &&
              core::status::kRefSaturated == status::kRefSaturated && core::status::kTripLatched == status::kTripLatched);
static_assert(static_cast<int>(core::Fault::kOvercurrent) == static_cast<int>(FaultCode::kOvercurrent) &&
              static_cast<int>(core::Fault::kDcOvervoltage) == static_cast<int>(FaultCode::kDcOvervoltage) &&
              static_cast<int>(core::Fault::kCmdTimeout) == static_cast<int>(FaultCode::kCmdTimeout) &&
              static_cast<int>(core::Fault::kHbTimeout) == static_cast<int>(FaultCode::kHbTimeout));
static_assert(static_cast<int>(core::State::kFault) == static_cast<int>(NodeState::kFault) &&
              static_cast<int>(core::State::kRunning) == static_cast<int>(NodeState::kRunning) &&
              static_cast<int>(core::State::kStandby) == static_cast<int>(NodeState::kStandby));
static_assert(core::kModulationRawMax == scale::kModulationRawMax);
static_assert(static_cast<double>(core::kVoltPerLsb) == static_cast<float>(scale::kVoltageV) &&
              static_cast<double>(core::kModulationPerLsb) == static_cast<float>(scale::kModulation));

// A duration in samples: T / T_x, an integer when T is one up to rounding.
std::uint32_t Samples(double t_s, double ts_s) noexcept {
  const double n = t_s / ts_s;
  return static_cast<std::uint32_t>(std::floor(n + 1e-6));
}

// The raw value the decoder read (its physical value is raw * factor, so this is exact for a decoded
// command); a value from elsewhere is rounded to the protocol's resolution and saturated.
std::int16_t Raw(double value, double factor) noexcept {
  if (!std::isfinite(value)) return 0;
  const double r = std::nearbyint(value / factor);
  return static_cast<std::int16_t>(r > 32767.0 ? 32767.0 : r < -32767.0 ? -32767.0 : r);
}
}  // namespace

core::Config ToCoreConfig(const BoardLogicConfig& cfg, double heartbeat_period_s) noexcept {
  core::Config c;
  c.sample_period_ns = static_cast<std::uint32_t>(std::llround(cfg.sample_period_s * 1e9));
  c.cmd_miss_limit = cfg.cmd_miss_limit;
  c.hb_timeout_samples = Samples(cfg.heartbeat_timeout_s, cfg.sample_period_s);
  c.hb_period_samples = Samples(heartbeat_period_s, cfg.sample_period_s);
  c.fault_repeat_samples = Samples(cfg.fault_repeat_s, cfg.sample_period_s);
  c.trip_current_a = static_cast<float>(cfg.trip_current_a);
  c.dc_overvoltage_v = static_cast<float>(cfg.dc_overvoltage_v);
  c.dc_undervoltage_v = static_cast<float>(cfg.dc_undervoltage_v);
  return c;
}

std::uint16_t BoardLogic::BeginSample(std::uint64_t sample, const std::array<double, 3>& i, double v_dc_v) noexcept {
  v_dc_v_ = v_dc_v;
  const float fi[3] = {static_cast<float>(i[0]), static_cast<float>(i[1]), static_cast<float>(i[2])};
  return core_.BeginSample(sample, fi, static_cast<float>(v_dc_v));
}

void BoardLogic::OnCommand(const CommandPayload& c) noexcept {
  core::Command k;
  k.sample = c.sample;
  k.sample_bits = c.sample_bits;
  const bool mod = c.mode == RefMode::kModulation;
  k.mode = mod ? core::RefMode::kModulation : core::RefMode::kVoltage;
  for (std::size_t x = 0; x < 3; ++x) k.ref_raw[x] = Raw(c.ref[x], mod ? scale::kModulation : scale::kVoltageV);
  k.gate_enable = c.gate_enable;
  if (core_.OnCommand(k)) cmd_ = c;
}

BoardOutput BoardLogic::EndSample() noexcept {
  const core::Output& o = core_.EndSample();
  BoardOutput out;
  if (o.have_ref) {
    const double half = v_dc_v_ / 2.0;
    const bool mod = o.mode == core::RefMode::kModulation;
    for (std::size_t k = 0; k < 3; ++k) {
      // The decoder's value of the raw reference (GetI16(...) * factor), then the core's clamp.
      const double ref = o.ref_raw[k] * (mod ? scale::kModulation : scale::kVoltageV);
      const double u = mod ? ref * half : ref;
      out.u_leg_v[k] = o.clamp[k] > 0 ? half : o.clamp[k] < 0 ? -half : u;
    }
  }
  out.gates_enabled = o.gates_enabled;
  return out;
}

bool BoardLogic::TakeHeartbeat(HeartbeatPayload* out) noexcept {
  core::Heartbeat h;
  if (!core_.HeartbeatDue(&h)) return false;
  *out = HeartbeatPayload{static_cast<NodeState>(h.state), kProtocolVersion, h.uptime_ms, h.rx_errors};
  return true;
}

bool BoardLogic::TakeFaultReport(FaultPayload* out) noexcept {
  core::FaultReport f;
  if (!core_.TakeFaultReport(&f)) return false;
  *out = FaultPayload{static_cast<FaultCode>(f.code), f.status, f.sample};
  return true;
}

}  // namespace svoc::board
