// Feedback estimator, eqs. (28)-(32) (Fig. 8), on analytic current signals (types.hpp).
// (28): phases in a-b-c order, P1 = P2 at +120 deg = P3 at +240 deg; indices wrap modulo 3 (32).
// One faulty phase i (29):   i_ip = -(sum of the two healthy phases' currents).
// Two faulty phases, healthy k (30)-(31), which state one relation:
//                            i_(k+n)p = i_k * e^{-j n 120 deg},  n = 1, 2.
// No faulty phase: the measured currents. All three faulty: no healthy reference exists; the
// measured currents are used (mode kAllFaulty is reported).
// The estimate replaces the feedback into the S-VOC only, never the loop signals (NOTES 9).
// Pure, noexcept, allocation-free.
#pragma once

#include <array>

#include "control/types.hpp"

namespace svoc::control {

enum class EstimatorMode : std::uint8_t { kOff = 0, kOnePhase = 1, kTwoPhase = 2, kAllFaulty = 3 };

struct EstimatedFeedback {
  AbcZ i;
  EstimatorMode mode;
};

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
