// The split's second mode, "regulator on the board" (docs/CONTROL_DESIGN.md section 13.2's fallback,
// 13.9): the per-phase voltage regulator of the controller (rt_app/control/nested_loop.hpp
// VoltageRegulator and CurrentReference) in float32, run by the board every sample on its own QSG
// phasor of v_pcc and its instantaneous v_pcc, against the host's oscillator phasor V* (advanced by
// SplitLoop). Per phase x, in the frame of u = V*/|V*|:
//   E_dq   = |V*| - V_pcc,dq u*                  (V_pcc,dq from the board's QSG)
//   slow   = X + j w C_ff |V*|,   tot = kp_v E_dq + slow
//   E_fast = (Re V* - v_pcc + j (Im V* - Im Z_pcc)) u*       (the instantaneous error's sync value)
//   s      = min(1, sqrt2 Imax / max(|tot|, |kp_v E_fast + slow|))
//   i_ref  = clamp(s (kp_v (Re V* - v_pcc) + Re(slow u)), +-sqrt2 Imax)
//   X     += T_x (ki_rot E_dq + k_aw (s - 1) tot)
// ki_rot = ki_v e^{-j rot}: the configured one or the island's, as the host's supervisory logic says
// (BoardRegulatorConfig holds both; the reference's island flag picks); X is reset whenever the
// reference asks for the gates off (the host's safe state: before the start, on a trip).
// Freestanding (README.md here): no heap, no exceptions, no OS; <stdint.h> and sqrtf only.
#pragma once

#include <stdint.h>

namespace svoc::board::core {

struct BoardRegulatorConfig {
  float ts_s = 50e-6f;              // T_x
  float kp_v = 0.25f;               // A/V
  float ki_re = 0.0f, ki_im = 0.0f;            // ki_v e^{-j rot}, configured (A/(V s))
  float ki_island_re = 0.0f, ki_island_im = 0.0f;  // the island's
  float k_aw = 0.0f;                // 1/s, back-calculation
  float c_ff_f = 0.0f;              // F, the capacitor feed-forward
  float i_max_pk_a = 14.142136f;    // sqrt2 Imax
};

class BoardRegulator {
 public:
  constexpr explicit BoardRegulator(const BoardRegulatorConfig& c = BoardRegulatorConfig{}) noexcept : cfg_(c) {}

  // One phase, one sample: V* (v_re, v_im, at this sample), the board's QSG phasor of v_pcc (z_re,
  // z_im), the instantaneous v_pcc, omega; island: the island's integral gain. Returns i_ref (A).
  float Step(int x, float v_re, float v_im, float z_re, float z_im, float v_pcc, float omega, bool island) noexcept;
  void Reset() noexcept;

  float integrator_re(int x) const noexcept { return x_re_[x]; }
  float integrator_im(int x) const noexcept { return x_im_[x]; }
  float scale(int x) const noexcept { return s_[x]; }
  const BoardRegulatorConfig& config() const noexcept { return cfg_; }

 private:
  BoardRegulatorConfig cfg_;
  float x_re_[3] = {0.0f, 0.0f, 0.0f}, x_im_[3] = {0.0f, 0.0f, 0.0f};
  float s_[3] = {1.0f, 1.0f, 1.0f};
};

}  // namespace svoc::board::core
