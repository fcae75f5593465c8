// The board's quadrature-signal generators for the split's board -> host phasors
// (docs/CONTROL_DESIGN.md section 13.3): the controller's QSG (rt_app/control/qsg.hpp: a SOGI with a
// dc estimator, Tustin pre-warped at omega) in float32, for the nine measured signals (v_pcc, i_inv,
// v_grid of each phase) with one discretisation shared by all of them, retuned (outside the sample
// interrupt) when the host's omega moves by more than retune_rad_s. Each output is the analytic signal x' + j qx' of its input: a
// band-pass at omega whose output has only the slow (<~200 rad/s) content, i.e. the anti-aliasing
// filter of the exchange-rate phasors.
// Freestanding (README.md here): no heap, no exceptions, no OS; <stdint.h> only.
#pragma once

#include <stdint.h>

namespace svoc::board::core {

struct QsgConfig {
  float k = 1.2f;               // SOGI gain
  float k_dc = 0.3f;            // dc-estimator gain
  float ts_s = 50e-6f;          // T_x
  float retune_rad_s = 0.0628f; // 0.01 Hz
};

struct Phasor {
  float re = 0.0f, im = 0.0f;
};

// The nine signals of one sample, in this order: i_inv a b c, v_pcc a b c, v_grid a b c.
inline constexpr int kQsgSignals = 9;

class BoardQsg {
 public:
  constexpr explicit BoardQsg(const QsgConfig& cfg = QsgConfig{}) noexcept : cfg_(cfg) {}

  // The discretisation for omega (rad/s), into the inactive coefficient set; Step() takes it over at
  // its next sample. ~500 instructions: on an MCU call it outside the sample interrupt (the main
  // loop, when a reference with a new omega arrived: NeedsRetune()), never concurrently with itself;
  // the sample interrupt may preempt it (the set becomes visible only when complete).
  void Retune(float omega_rad_s) noexcept;
  // omega moved by more than retune_rad_s from the set in force (or pending), or none yet.
  bool NeedsRetune(float omega_rad_s) const noexcept;
  // One sample of the nine signals (i_inv_a[3], v_pcc_v[3], v_grid_v[3]) with the set in force.
  void Step(const float i_inv_a[3], const float v_pcc_v[3], const float v_grid_v[3]) noexcept;
  void Reset() noexcept;

  // Signal j's phasor (x' + j qx') after the last Step.
  Phasor phasor(int j) const noexcept { return {s_[j][0], s_[j][1]}; }
  float dc(int j) const noexcept { return s_[j][2]; }
  float tuned_omega() const noexcept { return set_[cur_].omega; }
  uint32_t retunes() const noexcept { return retunes_; }
  // The discretisation in force (state transition m, input gain g applied to x_n + x_{n-1}).
  float m(int r, int c) const noexcept { return set_[cur_].m[r][c]; }
  float g(int r) const noexcept { return set_[cur_].g[r]; }

 private:
  struct Coefficients {
    float omega = -1.0f;  // none yet
    float m[3][3] = {{0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}};
    float g[3] = {0.0f, 0.0f, 0.0f};
  };
  QsgConfig cfg_;
  Coefficients set_[2]{};
  uint8_t cur_ = 0;
  volatile bool ready_ = false;  // set_[cur_ ^ 1] is complete and newer than set_[cur_]
  float s_[kQsgSignals][3] = {};
  float prev_[kQsgSignals] = {};
  uint32_t retunes_ = 0;
};

}  // namespace svoc::board::core
