#include "rt_app/control/split_host.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace svoc::control {

ControllerParams SplitHostParams(const ControllerParams& p, int divider) {
  ControllerParams q = p;
  q.ts_s = p.ts_s * divider;
  return q;
}

SplitHost::SplitHost(ControllerKind kind, const ControllerParams& p, const SplitTiming& timing)
    : timing_(timing), kp_v_(p.loop.kp_v) {
  if (kind == ControllerKind::kBaseline) {
    throw std::invalid_argument("the split control has no host half for the baseline controller (svoc, svoc-noest only)");
  }
  if (timing.divider < 1 || timing.divider > 1000 || timing.delay_samples < 0 || timing.delay_samples > 100000) {
    throw std::invalid_argument("split timing: divider " + std::to_string(timing.divider) + " (allowed 1..1000), delay " +
                                std::to_string(timing.delay_samples) + " samples (allowed 0..100000)");
  }
  timing_.ts_s = p.ts_s;
  ctrl_ = MakeController(kind, SplitHostParams(p, timing.divider));
}

void SplitHost::Reset() noexcept {
  ctrl_->Reset();
  have_last_ = false;
  expected_k_ = 0;
}

void SplitHost::Step(const SplitFeedback& fb, SplitCommand* cmd) noexcept {
  const double te = timing_.ts_s * timing_.divider;
  PhasorInputs in;
  if (fb.received || !have_last_) {
    in.v_pcc = fb.v_pcc;
    in.i_inv = fb.i_inv;
    in.v_grid = fb.v_grid;
    in.v_dc_v = fb.v_dc_v;
    in.grid_breaker_closed = fb.grid_breaker_closed;
    expected_k_ = fb.sample;
  } else {
    // Lost: the last phasors, turned on by one exchange at the oscillator's frequency.
    in = last_;
    const Complex rot = std::polar(1.0, ctrl_->telemetry().freq_hz * 2.0 * kPi * te);
    for (int x = 0; x < 3; ++x) {
      in.v_pcc[x] *= rot;
      in.i_inv[x] *= rot;
      in.v_grid[x] *= rot;
    }
    expected_k_ += static_cast<std::uint64_t>(timing_.divider);
  }
  if (!fb.received) ++lost_feedback_;
  in.sample = exchanges_;
  in.t_s = static_cast<double>(expected_k_) * timing_.ts_s;
  last_ = in;
  have_last_ = true;
  ++exchanges_;

  PhasorOutputs out;
  ctrl_->StepPhasors(in, &out);
  // Predict to n0 = k + D: the phasors turn at omega over D samples.
  const Complex rot = std::polar(1.0, out.omega_rad_s * timing_.delay_samples * timing_.ts_s);
  cmd->valid_from = expected_k_ + static_cast<std::uint64_t>(timing_.delay_samples);
  cmd->omega_rad_s = out.omega_rad_s;
  cmd->gate_enable = out.gates_enabled;
  cmd->island_integral = out.island_integral;
  for (int x = 0; x < 3; ++x) {
    cmd->v_ref[x] = out.v_ref[x] * rot;
    cmd->a[x] = out.a[x] * rot;
    cmd->scale[x] = out.scale[x];
  }
}

}  // namespace svoc::control
