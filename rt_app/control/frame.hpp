// Per-phase reference-frame transforms, eqs. (23)-(27), in the convention of types.hpp.
// (23)  V*_d = |v*|, V*_q = 0.          (24)  u = v*/|v*| = u_d + j u_q (unit reference).
// (25)-(26)  Z_dq = z * conj(u):  Z_d = u_d x + u_q x_q,  Z_q = u_d x_q - u_q x
//            (the paper's q is -Z_q: its matrix [[u_d, u_q], [u_q, -u_d]] is a reflection).
// (27)  x = Re(Z_dq u) = u_d Z_d - u_q Z_q  (instantaneous value back in the phase).
// Pure, noexcept, allocation-free (real-time safe).
#pragma once

#include <cmath>

#include "rt_app/control/types.hpp"

namespace svoc::control {

// Unit reference of a phase from its analytic reference voltage; (1, 0) if |v*| is ~0.
inline Complex UnitReference(Complex v_ref) noexcept {
  const double m = Mag(v_ref);
  return m > 1e-9 ? v_ref / m : Complex{1.0, 0.0};
}
// (25)/(26): analytic signal (x + j x_q) -> synchronous frame of the phase.
inline Complex ToSync(Complex z, Complex u) noexcept { return z * std::conj(u); }
// Inverse of the above (complex).
inline Complex FromSync(Complex zdq, Complex u) noexcept { return zdq * u; }
// (27): synchronous frame -> instantaneous value.
inline double ToInstant(Complex zdq, Complex u) noexcept {
  return u.real() * zdq.real() - u.imag() * zdq.imag();
}

}  // namespace svoc::control
