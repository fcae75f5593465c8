// Symmetrical components (eqs. 19-22) of per-phase ANALYTIC signals (types.hpp), and the Clarke pair.
// With analytic signals the operator a acts exactly (a*x means Re(a (x + j x_q))), and the
// result is the analytic signal of phase a of each sequence:
//   z+ = (z_a + a z_b + a^2 z_c)/3,   z- = (z_a + a^2 z_b + a z_c)/3,   z0 = (z_a + z_b + z_c)/3.
// Phase b, c of each sequence: positive z+ a^2, z+ a; negative z- a, z- a^2; zero z0.
// All functions are pure, noexcept, allocation-free (real-time safe).
#pragma once

#include "rt_app/control/types.hpp"

namespace svoc::control {

struct Sequences {
  Complex pos, neg, zero;  // analytic signal of phase a of each sequence
};

inline Sequences SymmetricalComponents(const AbcZ& z) noexcept {
  return {(z[0] + kA * z[1] + kA2 * z[2]) / 3.0, (z[0] + kA2 * z[1] + kA * z[2]) / 3.0,
          (z[0] + z[1] + z[2]) / 3.0};
}

// Per-phase analytic signals of a set given by its sequence components (inverse of the above).
inline AbcZ FromSequences(const Sequences& s) noexcept {
  return {s.pos + s.neg + s.zero, s.pos * kA2 + s.neg * kA + s.zero, s.pos * kA + s.neg * kA2 + s.zero};
}

// Amplitude-invariant Clarke transform of instantaneous phase values: v_alpha + j v_beta.
inline Complex Clarke(const Abc& x) noexcept {
  return {(2.0 * x[0] - x[1] - x[2]) / 3.0, (x[1] - x[2]) / kSqrt3};
}
// Inverse Clarke (zero sequence zero), the matrix of eqs. (11)-(12).
inline Abc InverseClarke(Complex ab) noexcept {
  return {ab.real(), -0.5 * ab.real() + kSqrt3 / 2.0 * ab.imag(),
          -0.5 * ab.real() - kSqrt3 / 2.0 * ab.imag()};
}

}  // namespace svoc::control
