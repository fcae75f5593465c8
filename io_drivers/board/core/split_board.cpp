#include "io_drivers/board/core/split_board.hpp"

namespace svoc::board::core {

const SplitBoardTx& SplitBoard::BeginSample(uint64_t n, const float i[3], const float v_pcc[3], const float v_grid[3],
                                            float v_dc) noexcept {
  n_ = n;
  for (int x = 0; x < 3; ++x) {
    i_[x] = i[x];
    v_pcc_[x] = v_pcc[x];
  }
  v_dc_ = v_dc;
  // STATUS with GATES_ENABLED as the gates really were over the previous sample (BoardCore holds its
  // gate flag over the N_miss samples of a stale reference; the split switches them off at once).
  const uint16_t status = static_cast<uint16_t>((core_.BeginSample(n, i, v_dc) & ~status::kGatesEnabled) |
                                                (out_.gates_enabled ? status::kGatesEnabled : 0u));
  qsg_.Step(i, v_pcc, v_grid);
  tx_.n_frames = 0;
  if (cfg_.divider > 0 && n % cfg_.divider == 0) {
    SplitMeasurement m;
    m.k = static_cast<uint32_t>(n);
    for (int x = 0; x < 3; ++x) {
      m.i_inv[x] = qsg_.phasor(x);
      m.v_pcc[x] = qsg_.phasor(3 + x);
      m.v_grid[x] = qsg_.phasor(6 + x);
    }
    m.v_dc_v = v_dc;
    m.status = status;
    tx_.n_frames = enc_.EncodeMeasurement(m, cfg_.variant, tx_.frames);
  }
  tx_.heartbeat = core_.HeartbeatDue(&tx_.hb);
  tx_.fault = core_.TakeFaultReport(&tx_.fault_report);
  return tx_;
}

void SplitBoard::OnFrame(const SplitFrame& f) noexcept {
  const SplitRx r = dec_.OnFrame(f, n_);
  switch (r) {
    case SplitRx::kReference:
      if (!split_.OnReference(dec_.reference())) core_.OnRejectedFrame();  // older than the one in force
      newest_omega_ = dec_.reference().omega_rad_s;
      have_omega_ = true;
      break;
    case SplitRx::kBadLength:
    case SplitRx::kOutOfGroup:
    case SplitRx::kCrc:
    case SplitRx::kRepeated:
    case SplitRx::kBadCounter:
      core_.OnRejectedFrame();
      break;
    default:
      break;
  }
}

const SplitBoardOutput& SplitBoard::EndSample() noexcept {
  const SplitOutput& o = split_.Step(n_, i_, v_pcc_, v_dc_);
  // For BoardCore's gate logic and watchdog: a fresh reference answers this sample with its
  // GATE_ENABLE; before the first reference every sample is answered with the gates off (no timeout
  // before the link has started, as in the per-sample mode before the first command); a reference
  // gone stale answers nothing, so the watchdog trips N_miss samples later.
  if (!split_.active() || !split_.stale()) {
    Command c;
    c.sample = static_cast<uint32_t>(n_);
    c.sample_bits = 32;
    c.gate_enable = split_.active() && split_.gate_enable();
    core_.OnCommand(c);
  }
  const Output& co = core_.EndSample();
  out_.gates_enabled = co.gates_enabled && o.gate_request && !split_.stale();
  for (int x = 0; x < 3; ++x) {
    out_.u_leg_v[x] = out_.gates_enabled ? o.u_leg_v[x] : 0.0f;
    out_.duty[x] = out_.gates_enabled ? o.duty[x] : 0.5f;
  }
  return out_;
}

void SplitBoard::Background() noexcept {
  const float w = have_omega_ ? newest_omega_ : cfg_.omega0_rad_s;
  if (qsg_.NeedsRetune(w)) qsg_.Retune(w);
}

}  // namespace svoc::board::core
