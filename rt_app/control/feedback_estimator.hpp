// Feedback estimator, eqs. (28)-(32) (Fig. 8), on analytic current signals (types.hpp).
// (28): phases in a-b-c order, P1 = P2 at +120 deg = P3 at +240 deg; indices wrap modulo 3 (32).
// One faulty phase i (29):   i_ip = -(sum of the two healthy phases' currents).
// Two faulty phases, healthy k (30)-(31), which state one relation:
//                            i_(k+n)p = i_k * e^{-j n 120 deg},  n = 1, 2.
// No faulty phase: the measured currents. All three faulty: no healthy reference exists; the
// measured currents are used (mode kAllFaulty is reported).
// The estimate replaces the feedback into the S-VOC only, never the loop signals.
// Pure, noexcept, allocation-free.
#pragma once

#include <array>

#include "rt_app/control/types.hpp"

namespace svoc::control {

enum class EstimatorMode : std::uint8_t { kOff = 0, kOnePhase = 1, kTwoPhase = 2, kAllFaulty = 3 };

struct EstimatedFeedback {
  AbcZ i;
  EstimatorMode mode;
};

// Synchronising feedback of a voltage-controlled phase (docs/CONTROL_DESIGN.md section 6): the
// measured current plus the current that would flow through the grid reactance x_grid for the voltage
// error the loop has not removed,  i_x + (v*_x - v_pcc,x) / (j x_grid)  (analytic, A peak). The voltage
// loop drives v_pcc to v* (integral action), so in steady state the term is zero and the oscillators
// see the measured current; while the current limiter holds the PCC away from v* it restores what a
// voltage source behind x_grid would deliver: P = |v*| |v_pcc| sin(delta) / (2 x_grid) on top of the
// measured P, the synchronising torque a current-limited grid-forming source otherwise loses (it then
// slips poles as soon as the grid's frequency leaves the range the limited power can hold).
// y_grid = 1 / (j x_grid) = -j / x_grid (0 disables). Pure, noexcept, allocation-free.
inline AbcZ SynchronisingFeedback(const AbcZ& i_meas, const AbcZ& v_ref, const AbcZ& v_pcc, Complex y_grid) noexcept {
  AbcZ i{};
  for (int x = 0; x < 3; ++x) i[x] = i_meas[x] + y_grid * (v_ref[x] - v_pcc[x]);
  return i;
}

inline EstimatedFeedback EstimateFeedback(const AbcZ& i_meas, const std::array<bool, 3>& faulty) noexcept {
  const int n = int(faulty[0]) + int(faulty[1]) + int(faulty[2]);
  EstimatedFeedback out{i_meas, EstimatorMode::kOff};
  if (n == 1) {
    const int i = faulty[0] ? 0 : (faulty[1] ? 1 : 2);
    out.i[i] = -(i_meas[(i + 1) % 3] + i_meas[(i + 2) % 3]);
    out.mode = EstimatorMode::kOnePhase;
  } else if (n == 2) {
    const int k = !faulty[0] ? 0 : (!faulty[1] ? 1 : 2);
    out.i[(k + 1) % 3] = i_meas[k] * kA2;  // e^{-j120}
    out.i[(k + 2) % 3] = i_meas[k] * kA;   // e^{-j240} = e^{+j120}
    out.mode = EstimatorMode::kTwoPhase;
  } else if (n == 3) {
    out.mode = EstimatorMode::kAllFaulty;
  }
  return out;
}

}  // namespace svoc::control
