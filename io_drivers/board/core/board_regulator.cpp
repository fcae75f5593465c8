#include "io_drivers/board/core/board_regulator.hpp"

namespace svoc::board::core {

namespace {
inline float Clamp(float x, float lo, float hi) noexcept { return x > hi ? hi : x < lo ? lo : x; }
inline float Sqrt(float x) noexcept { return x > 0.0f ? __builtin_sqrtf(x) : 0.0f; }
}  // namespace

void BoardRegulator::Reset() noexcept {
  for (int x = 0; x < 3; ++x) {
    x_re_[x] = 0.0f;
    x_im_[x] = 0.0f;
    s_[x] = 1.0f;
  }
}

float BoardRegulator::Step(int x, float v_re, float v_im, float z_re, float z_im, float v_pcc, float omega,
                           bool island) noexcept {
  const float vm = Sqrt(v_re * v_re + v_im * v_im);
  const bool unit = vm > 1e-9f;
  const float ur = unit ? v_re / vm : 1.0f, ui = unit ? v_im / vm : 0.0f;
  // E_dq = |V*| - Z u*
  const float ed_re = vm - (z_re * ur + z_im * ui);
  const float ed_im = -(z_im * ur - z_re * ui);
  const float e_inst = v_re - v_pcc;
  const float f_re = e_inst, f_im = v_im - z_im;  // the fast error, stationary
  const float ef_re = f_re * ur + f_im * ui, ef_im = f_im * ur - f_re * ui;
  const float sl_re = x_re_[x], sl_im = x_im_[x] + omega * cfg_.c_ff_f * vm;
  const float kp = cfg_.kp_v;
  const float t_re = kp * ed_re + sl_re, t_im = kp * ed_im + sl_im;
  const float tf_re = kp * ef_re + sl_re, tf_im = kp * ef_im + sl_im;
  const float m2a = t_re * t_re + t_im * t_im, m2b = tf_re * tf_re + tf_im * tf_im;
  const float mag = Sqrt(m2a > m2b ? m2a : m2b);
  const float s = mag > cfg_.i_max_pk_a ? cfg_.i_max_pk_a / mag : 1.0f;
  const float ki_re = island ? cfg_.ki_island_re : cfg_.ki_re, ki_im = island ? cfg_.ki_island_im : cfg_.ki_im;
  const float aw = cfg_.k_aw * (s - 1.0f);
  x_re_[x] += cfg_.ts_s * (ki_re * ed_re - ki_im * ed_im + aw * t_re);
  x_im_[x] += cfg_.ts_s * (ki_re * ed_im + ki_im * ed_re + aw * t_im);
  s_[x] = s;
  const float slow_inst = ur * sl_re - ui * sl_im;
  return Clamp(s * (kp * e_inst + slow_inst), -cfg_.i_max_pk_a, cfg_.i_max_pk_a);
}

}  // namespace svoc::board::core
