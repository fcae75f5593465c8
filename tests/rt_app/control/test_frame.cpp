// Per-phase reference-frame transforms, eqs. (23)-(27).
#include <gtest/gtest.h>

#include <random>

#include "rt_app/control/frame.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using namespace svoc::control;

TEST(Frame, RoundTripsExactlyWithIdealQuadrature) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-100.0, 100.0), ang(-kPi, kPi);
  for (int n = 0; n < 1000; ++n) {
    const double x_pk = d(rng), phi = ang(rng), th = ang(rng);
    const Complex z = std::polar(x_pk, phi);          // x + j x_q with ideal quadrature
    const Complex v_ref = std::polar(70.0 + d(rng) * 0.1, th);
    const Complex u = UnitReference(v_ref);          // (24)
    const Complex zdq = ToSync(z, u);                // (25)/(26)
    EXPECT_NEAR(std::abs(FromSync(zdq, u) - z), 0.0, 1e-12);
    EXPECT_NEAR(ToInstant(zdq, u), z.real(), 1e-12);  // (27)
    // The paper's printed matrix [[u_d, u_q], [u_q, -u_d]] gives the same d and minus our q.
    const double d_paper = u.real() * z.real() + u.imag() * z.imag();
    const double q_paper = u.imag() * z.real() - u.real() * z.imag();
    EXPECT_NEAR(zdq.real(), d_paper, 1e-12);
    EXPECT_NEAR(zdq.imag(), -q_paper, 1e-12);
    // (27) with the paper's q gives the same instantaneous value.
    EXPECT_NEAR(u.real() * d_paper + u.imag() * q_paper, z.real(), 1e-12);
  }
}

TEST(Frame, ReferenceItselfMapsToDAxis) {
  // (23): V*_d = |v*|, V*_q = 0.
  const Complex v_ref = std::polar(70.7, 1.1);
  const Complex vdq = ToSync(v_ref, UnitReference(v_ref));
  EXPECT_NEAR(vdq.real(), 70.7, 1e-12);
  EXPECT_NEAR(vdq.imag(), 0.0, 1e-12);
}

TEST(Frame, LaggingCurrentHasNegativeQAndPositiveReactivePower) {
  // Convention check: a current lagging the voltage by 90 deg lies on -q and gives Q > 0.
  const Complex v = std::polar(70.7, 0.4);
  const Complex i = v / std::abs(v) * std::polar(10.0, -kPi / 2);
  const Complex idq = ToSync(i, UnitReference(v));
  EXPECT_NEAR(idq.real(), 0.0, 1e-12);
  EXPECT_NEAR(idq.imag(), -10.0, 1e-12);
  EXPECT_GT((0.5 * v * std::conj(i)).imag(), 0.0);
}

}  // namespace
}  // namespace svoc::test
