#include "io_drivers/board/core/board_qsg.hpp"

namespace svoc::board::core {

namespace {
inline float Abs(float x) noexcept { return x < 0.0f ? -x : x; }
}  // namespace

// The controller's discretisation (rt_app/control/qsg.cpp) in float32:
//   a = [[-k w, -w, -k w], [w, 0, 0], [-k_dc w, 0, -k_dc w]],  b = [k w, 0, k_dc w]
//   T' = 2 tan(w Ts / 2) / w (pre-warped Tustin),  h = T' / 2
//   m = (I - a h)^-1 (I + a h),  g = (I - a h)^-1 b h
// tan by its Taylor series (w Ts / 2 ~ 0.008: the remainder 62 x^9 / 2835 < 1e-19); the 3 x 3
// inverse by cofactors (I - a h is within ~0.01 of I, so its condition number is ~1).
void BoardQsg::Retune(float w) noexcept {
  if (ready_) return;  // the previous set is not taken over yet
  Coefficients& out = set_[cur_ ^ 1];
  out.omega = w;
  ++retunes_;
  const float x = 0.5f * w * cfg_.ts_s, x2 = x * x;
  const float tan_x = x * (1.0f + x2 * (1.0f / 3.0f + x2 * (2.0f / 15.0f + x2 * (17.0f / 315.0f))));
  const float h = w > 0.0f ? tan_x / w : 0.5f * cfg_.ts_s;  // T'/2
  const float a[3][3] = {{-cfg_.k * w, -w, -cfg_.k * w}, {w, 0.0f, 0.0f}, {-cfg_.k_dc * w, 0.0f, -cfg_.k_dc * w}};
  float p[3][3], q[3][3];  // p = I - a h, q = I + a h
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const float e = r == c ? 1.0f : 0.0f;
      p[r][c] = e - a[r][c] * h;
      q[r][c] = e + a[r][c] * h;
    }
  float inv[3][3];
  inv[0][0] = p[1][1] * p[2][2] - p[1][2] * p[2][1];
  inv[0][1] = p[0][2] * p[2][1] - p[0][1] * p[2][2];
  inv[0][2] = p[0][1] * p[1][2] - p[0][2] * p[1][1];
  inv[1][0] = p[1][2] * p[2][0] - p[1][0] * p[2][2];
  inv[1][1] = p[0][0] * p[2][2] - p[0][2] * p[2][0];
  inv[1][2] = p[0][2] * p[1][0] - p[0][0] * p[1][2];
  inv[2][0] = p[1][0] * p[2][1] - p[1][1] * p[2][0];
  inv[2][1] = p[0][1] * p[2][0] - p[0][0] * p[2][1];
  inv[2][2] = p[0][0] * p[1][1] - p[0][1] * p[1][0];
  const float det_inv = 1.0f / (p[0][0] * inv[0][0] + p[0][1] * inv[1][0] + p[0][2] * inv[2][0]);
  const float b[3] = {cfg_.k * w * h, 0.0f, cfg_.k_dc * w * h};
  for (int r = 0; r < 3; ++r) {
    float gr = 0.0f;
    for (int c = 0; c < 3; ++c) {
      float mrc = 0.0f;
      for (int j = 0; j < 3; ++j) mrc += inv[r][j] * q[j][c];
      out.m[r][c] = mrc * det_inv;
      gr += inv[r][c] * b[c];
    }
    out.g[r] = gr * det_inv;
  }
  __asm__ volatile("" ::: "memory");  // the set is written before it is announced
  ready_ = true;
}

bool BoardQsg::NeedsRetune(float w) const noexcept {
  const float tuned = ready_ ? set_[cur_ ^ 1].omega : set_[cur_].omega;
  return tuned < 0.0f || Abs(w - tuned) > cfg_.retune_rad_s;
}

void BoardQsg::Step(const float i[3], const float v[3], const float vg[3]) noexcept {
  if (ready_) {  // take over the new set (a retune completed since the last sample)
    cur_ = static_cast<uint8_t>(cur_ ^ 1);
    ready_ = false;
  }
  const Coefficients& k = set_[cur_];
  const float x[kQsgSignals] = {i[0], i[1], i[2], v[0], v[1], v[2], vg[0], vg[1], vg[2]};
  // The coefficients in registers for the nine signals (FPv4 has 32 single-precision registers).
  const float m00 = k.m[0][0], m01 = k.m[0][1], m02 = k.m[0][2], m10 = k.m[1][0], m11 = k.m[1][1], m12 = k.m[1][2];
  const float m20 = k.m[2][0], m21 = k.m[2][1], m22 = k.m[2][2], g0 = k.g[0], g1 = k.g[1], g2 = k.g[2];
  for (int j = 0; j < kQsgSignals; ++j) {
    float* s = s_[j];
    const float u = x[j] + prev_[j];
    const float a = s[0], b = s[1], c = s[2];
    s[0] = m00 * a + m01 * b + m02 * c + g0 * u;
    s[1] = m10 * a + m11 * b + m12 * c + g1 * u;
    s[2] = m20 * a + m21 * b + m22 * c + g2 * u;
    prev_[j] = x[j];
  }
}

void BoardQsg::Reset() noexcept {
  for (int j = 0; j < kQsgSignals; ++j) {
    s_[j][0] = s_[j][1] = s_[j][2] = 0.0f;
    prev_[j] = 0.0f;
  }
}

}  // namespace svoc::board::core
