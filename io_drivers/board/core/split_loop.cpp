#include "io_drivers/board/core/split_loop.hpp"

namespace svoc::board::core {

namespace {
inline float Clamp(float x, float lo, float hi) noexcept { return x > hi ? hi : x < lo ? lo : x; }
}  // namespace

bool SplitLoop::OnReference(const SplitReference& r) noexcept {
  const uint8_t last = static_cast<uint8_t>((cur_ + pending_) % kSlots);  // the newest pending (or cur_)
  const uint64_t newest = pending_ > 0 || active_ ? buf_[last].valid_from : 0;
  if ((pending_ > 0 || active_) && r.valid_from < newest) return false;
  if (pending_ == kSlots - 1) {
    buf_[last] = r;  // full: the newest pending one is replaced
  } else {
    ++pending_;
    buf_[(cur_ + pending_) % kSlots] = r;
  }
  ++references_;
  return true;
}

// e^{j theta}, theta = omega T_x (|theta| <~ 0.03 rad at 50 us): cos and sin by their Taylor series to
// theta^6 / theta^7, whose remainders (theta^8/8!, theta^9/9! < 1e-16) are far below float32's epsilon.
void SplitLoop::Activate() noexcept {
  cur_ = static_cast<uint8_t>((cur_ + 1) % kSlots);
  --pending_;
  active_ = true;
  at_ = buf_[cur_].valid_from;
  const float t = buf_[cur_].omega_rad_s * cfg_.ts_s;
  const float t2 = t * t;
  rot_re_ = 1.0f - t2 * (0.5f - t2 * (1.0f / 24.0f - t2 * (1.0f / 720.0f)));
  rot_im_ = t * (1.0f - t2 * (1.0f / 6.0f - t2 * (1.0f / 120.0f - t2 * (1.0f / 5040.0f))));
}

void SplitLoop::Rotate() noexcept {
  for (PhaseReference& p : buf_[cur_].ph) {
    const float vr = p.v_re * rot_re_ - p.v_im * rot_im_;
    const float vi = p.v_re * rot_im_ + p.v_im * rot_re_;
    const float ar = p.a_re * rot_re_ - p.a_im * rot_im_;
    const float ai = p.a_re * rot_im_ + p.a_im * rot_re_;
    p.v_re = vr;
    p.v_im = vi;
    p.a_re = ar;
    p.a_im = ai;
  }
  ++at_;
}

const SplitOutput& SplitLoop::Step(uint64_t sample, const float i[3], const float v_pcc[3], float v_dc) noexcept {
  static constexpr Phasor kZero[3]{};
  return Step(sample, i, v_pcc, v_dc, kZero);
}

const SplitOutput& SplitLoop::Step(uint64_t sample, const float i[3], const float v_pcc[3], float v_dc,
                                   const Phasor z_pcc[3]) noexcept {
  while (pending_ > 0 && buf_[(cur_ + 1) % kSlots].valid_from <= sample) Activate();
  const SplitReference& cur = buf_[cur_];
  // To this sample: one rotation per sample; more after a late reference or a skipped sample
  // (bounded by the hold limit, beyond which the reference is stale anyway).
  while (active_ && at_ < sample && sample - cur.valid_from <= cfg_.max_hold_samples) Rotate();
  stale_ = !active_ || sample - cur.valid_from > cfg_.max_hold_samples || at_ != sample;
  const bool on_board = cfg_.mode == SplitMode::kRegulatorOnBoard;
  if (stale_ || (on_board && !cur.gate_enable)) {
    // The host's safe state (or no fresh reference): the board's integrators start again from zero.
    if (on_board) reg_.Reset();
    if (stale_) {
      ++stale_samples_;
      out_ = SplitOutput{};
      return out_;
    }
  }
  const float half = 0.5f * v_dc;
  const float inv_half = half > 1.0f ? 1.0f / half : 0.0f;
  for (int x = 0; x < 3; ++x) {
    const PhaseReference& p = cur.ph[x];
    const float i_ref = on_board ? reg_.Step(x, p.v_re, p.v_im, z_pcc[x].re, z_pcc[x].im, v_pcc[x], cur.omega_rad_s,
                                             cur.island_integral)
                                 : Clamp(p.kp_v_s * (p.v_re - v_pcc[x]) + p.a_re, -cfg_.i_max_pk_a, cfg_.i_max_pk_a);
    const float v = v_pcc[x] + cfg_.kp_i * (i_ref - i[x]);
    const float m = Clamp(v * inv_half, -1.0f, 1.0f);
    out_.i_ref_a[x] = i_ref;
    out_.m[x] = m;
    out_.u_leg_v[x] = m * half;
    out_.duty[x] = 0.5f + 0.5f * m;
  }
  out_.gate_request = cur.gate_enable && inv_half > 0.0f;
  return out_;
}

}  // namespace svoc::board::core
