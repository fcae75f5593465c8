// Signal conventions shared by every block of the controller. Written once, here.
//
// * Per-phase signals. Every single-phase quantity x(t) = X cos(wt + phi) (X in volts or amps PEAK) is
//   carried as its ANALYTIC signal  z = x + j*x_q,  where the quadrature x_q LAGS x by 90 degrees:
//   x_q = X sin(wt + phi). Hence z = X e^{j(wt+phi)} turns counter-clockwise and Re(z) is the
//   instantaneous value. The paper's "lagging orthogonal component" (Fig. 4) is x_q.
// * Phase order a-b-c: phase b lags phase a by 120 degrees; a = e^{j 2pi/3} (the paper's A, eq. 19).
// * Power per phase (generator convention, positive = delivered by the inverter into the PCC):
//   P + jQ = 1/2 * z_v * conj(z_i). Q > 0 means the inverter delivers lagging (inductive) current,
//   i.e. it supports the voltage.
// * alpha-beta (amplitude-invariant Clarke): v_alpha + j v_beta = 2/3 (v_a + a v_b + a^2 v_c) for the
//   instantaneous real phase values. A positive-sequence set turns counter-clockwise in alpha-beta.
// * Synchronous frame of one phase (eqs. 23-27): with the phase's unit reference u = v*/|v*|
//   (analytic), Z_dq = z * conj(u), i.e. d = Re, q = Im. This is a ROTATION (det +1). The paper's
//   2x2 matrix in (25)-(26) is a reflection: its q equals minus ours (Q_paper = -Q_here); (27) is the
//   same in both conventions: x = Re(Z_dq * u) = u_d Z_d - u_q Z_q.
#pragma once

#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>

namespace svoc::control {

using Complex = std::complex<double>;
using Abc = std::array<double, 3>;         // instantaneous per-phase values a, b, c
using AbcZ = std::array<Complex, 3>;       // per-phase analytic signals a, b, c

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kSqrt2 = std::numbers::sqrt2;
inline constexpr double kSqrt3 = std::numbers::sqrt3;
// a = e^{j 2pi/3} and a^2 = e^{j 4pi/3} = e^{-j 2pi/3}.
inline const Complex kA{-0.5, kSqrt3 / 2.0};
inline const Complex kA2{-0.5, -kSqrt3 / 2.0};

// |z|^2 and |z| without hypot(): std::abs / std::norm of a std::complex<double> call glibc's hypot
// (guarded against overflow, slow: it was 44 % of Step). The controller's signals are volts and amps,
// far from overflow.
inline double Norm2(Complex z) noexcept { return z.real() * z.real() + z.imag() * z.imag(); }
inline double Mag(Complex z) noexcept { return std::sqrt(Norm2(z)); }

// e^{-j 2pi k / 3}: rotation that takes phase a's analytic signal of a positive-sequence set to
// phase k's (k = 0, 1, 2 for a, b, c).
inline Complex PosSeqRotation(int k) noexcept { return k == 0 ? Complex{1.0, 0.0} : (k == 1 ? kA2 : kA); }

}  // namespace svoc::control
