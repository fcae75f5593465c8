#include "rt_app/app/split_can_host.hpp"

#include "io_drivers/board/core/board_core.hpp"
#include "io_drivers/board/split_can.hpp"

namespace svoc::app {

namespace {
constexpr std::uint64_t kHeartbeatSamples = 200;  // 10 ms at 20 kHz
}  // namespace

SplitCanHost::SplitCanHost(control::ControllerKind kind, const control::ControllerParams& cp,
                           const board::SplitExchange& ex, board::core::SplitVariant variant)
    : host_(kind, cp, control::SplitTiming{ex.divider, ex.delay_samples, cp.ts_s}),
      variant_(variant),
      kp_v_(static_cast<float>(cp.loop.kp_v)) {}

const SplitHostTx& SplitCanHost::OnFrame(const board::CanFrame& f) noexcept {
  tx_.n = 0;
  if (f.id < board::core::split_id::kMeasClassic0 || f.id > board::core::split_id::kMeasFd) return tx_;
  if (dec_.OnFrame(board::FromCanFrame(f), last_k_) != board::core::SplitRx::kMeasurement) return tx_;
  Exchange(dec_.measurement());
  return tx_;
}

void SplitCanHost::Exchange(const board::core::SplitMeasurement& m) noexcept {
  control::SplitFeedback fb;
  fb.sample = board::core::WidenSample32(last_k_, m.k);
  for (int x = 0; x < 3; ++x) {
    fb.v_pcc[x] = {m.v_pcc[x].re, m.v_pcc[x].im};
    fb.i_inv[x] = {m.i_inv[x].re, m.i_inv[x].im};
    fb.v_grid[x] = {m.v_grid[x].re, m.v_grid[x].im};
  }
  fb.v_dc_v = m.v_dc_v;
  fb.status = m.status;
  last_k_ = fb.sample;
  if ((m.status & board::core::status::kTripLatched) != 0) {
    host_.controller().TripExternal({control::TripCause::kBoardTrip, -1, double(m.status), 0.0, host_.exchanges()});
  }
  control::SplitCommand cmd;
  host_.Step(fb, &cmd);
  // The board decodes the reference as QuantizeSplitReference does: float32 phasors, s = kp_v s.
  board::core::SplitReference r;
  r.valid_from = cmd.valid_from;
  r.omega_rad_s = static_cast<float>(cmd.omega_rad_s);
  r.gate_enable = cmd.gate_enable;
  for (int x = 0; x < 3; ++x) {
    r.ph[x].v_re = static_cast<float>(cmd.v_ref[x].real());
    r.ph[x].v_im = static_cast<float>(cmd.v_ref[x].imag());
    r.ph[x].a_re = static_cast<float>(cmd.a[x].real());
    r.ph[x].a_im = static_cast<float>(cmd.a[x].imag());
    r.ph[x].kp_v_s = kp_v_ * static_cast<float>(cmd.scale[x]);
  }
  board::core::SplitFrame sf[board::core::kSplitRefFrames];
  const int n = enc_.EncodeReference(r, kp_v_, variant_, sf);
  for (int j = 0; j < n; ++j) tx_.frames[tx_.n++] = board::ToCanFrame(sf[j]);
  if (last_k_ >= next_hb_k_) {
    const board::HeartbeatPayload hb{board::NodeState::kRunning, board::kProtocolVersionSplit,
                                     static_cast<std::uint32_t>(last_k_ / 20), 0,
                                     variant_ == board::core::SplitVariant::kFd ? board::LinkMode::kSplitFd
                                                                                : board::LinkMode::kSplitClassic};
    hb_enc_.EncodeHeartbeat(hb, false, &tx_.frames[tx_.n++]);
    ++heartbeats_;
    next_hb_k_ = (last_k_ / kHeartbeatSamples + 1) * kHeartbeatSamples;
  }
}

}  // namespace svoc::app
