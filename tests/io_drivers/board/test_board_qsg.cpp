// The board's float32 quadrature-signal generators (io_drivers/board/core/board_qsg.hpp) against
// the controller's double QSG (rt_app/control/qsg.hpp) on the same inputs.
//
// Bound. The discretisation (m, g) is computed in float32 with ~20 roundings on a chain of operands
// of size <= 1 (I - a h is within 0.01 of I, so the cofactor inverse has condition ~1): each entry
// is off by at most K u (u = 2^-24, K = 32 with margin), checked entry by entry against the
// controller's formula in double. The recursion s_{n+1} = m s_n + g (x_n + x_{n-1}) then carries a
// per-step local error
//   d <= ||dm|| |s|max + |dg| |x_n + x_{n-1}|max + 4u (||m|| |s|max + |g| |u|max) + 2u |g| |x|max
// (the matrix-vector product's rounding, the inputs' rounding to float), and the error at sample n
// is at most sum_k ||m^k||_inf d: that sum (the filter's l1 gain, ~1/(1 - |lambda|max)) is computed
// here in double from the controller's m. The test checks every sample and prints the ratio.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rt_app/control/qsg.hpp"
#include "io_drivers/board/core/board_qsg.hpp"

namespace svoc::board::core {
namespace {

constexpr double kU = 1.0 / 16777216.0;
constexpr double kK = 1.2, kKdc = 0.3, kTs = 50e-6;

struct Disc {
  Eigen::Matrix3d m;
  Eigen::Vector3d g;
};
Disc Double(double w) {  // rt_app/control/qsg.cpp's Tune
  Eigen::Matrix3d a;
  a << -kK * w, -w, -kK * w, w, 0.0, 0.0, -kKdc * w, 0.0, -kKdc * w;
  const Eigen::Vector3d b(kK * w, 0.0, kKdc * w);
  const double tp = 2.0 * std::tan(w * kTs / 2.0) / w;
  const Eigen::Matrix3d eye = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d inv = (eye - a * (tp / 2.0)).inverse();
  return {inv * (eye + a * (tp / 2.0)), inv * b * (tp / 2.0)};
}

TEST(BoardQsg, DiscretisationEqualsTheControllersWithinThirtyTwoUnitRoundoffs) {
  for (double f : {45.0, 49.5, 50.0, 50.3, 55.0}) {
    const double w = 2.0 * 3.141592653589793 * f;
    BoardQsg q;
    q.Retune(static_cast<float>(w));
    const float z[3] = {0.0f, 0.0f, 0.0f};
    q.Step(z, z, z);  // takes the new set over
    const Disc d = Double(w);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(q.m(r, c), d.m(r, c), 32 * kU * std::max(1.0, std::abs(d.m(r, c)))) << f;
      EXPECT_NEAR(q.g(r), d.g(r), 32 * kU * d.g.cwiseAbs().maxCoeff()) << f;
    }
  }
}

// Nine signals, 20 000 samples (1 s): 50 Hz with 5th / 7th harmonics, a dc offset and steps of the
// oscillator frequency every 0.1 s (so both retune at the same samples).
TEST(BoardQsg, PhasorsMatchTheControllersDoubleQsgWithinTheFloat32Bound) {
  const double w0 = 2.0 * 3.141592653589793 * 50.0;
  BoardQsg board;
  control::Qsg ref[9];
  for (auto& r : ref) r = control::Qsg(kK, kKdc, kTs, w0, 2.0 * 3.141592653589793 * 0.01);
  const Disc d = Double(w0);
  // sum_k ||m^k||_inf (the l1 gain of the state recursion), over 40 000 steps (converged).
  double l1 = 0.0;
  Eigen::Matrix3d mk = Eigen::Matrix3d::Identity();
  for (int k = 0; k < 40000; ++k) {
    l1 += mk.cwiseAbs().rowwise().sum().maxCoeff();
    mk = mk * d.m;
  }
  const double m_norm = d.m.cwiseAbs().rowwise().sum().maxCoeff(), g_max = d.g.cwiseAbs().maxCoeff();
  const double amp[9] = {10, 10, 10, 70, 70, 70, 70, 70, 70};
  double s_max = 0.0, worst = 0.0, worst_ratio = 0.0, bound = 0.0;
  for (int n = 0; n < 20000; ++n) {
    const double w = w0 + 0.5 * ((n / 2000) % 3 - 1);  // 0.5 rad/s steps: above the 0.063 rad/s retune
    const double t = n * kTs;
    float in[9];
    double x[9];
    for (int j = 0; j < 9; ++j) {
      const double ph = -2.0943951023931953 * (j % 3) + 0.3 * (j / 3);
      x[j] = amp[j] * (std::cos(w * t + ph) + 0.05 * std::cos(5 * (w * t + ph)) + 0.03 * std::cos(7 * (w * t + ph)) + 0.02);
      in[j] = static_cast<float>(x[j]);
    }
    if (board.NeedsRetune(static_cast<float>(w))) board.Retune(static_cast<float>(w));  // as the controller's Step
    board.Step(in, in + 3, in + 6);
    for (int j = 0; j < 9; ++j) {
      const std::complex<double> z = ref[j].Step(x[j], w);
      s_max = std::max({s_max, std::abs(z.real()), std::abs(z.imag()), std::abs(ref[j].dc())});
      const double x_max = amp[j] * 1.1, u_max = 2 * x_max;
      const double dm = 3 * 32 * kU * std::max(1.0, m_norm), dg = 32 * kU * g_max;
      const double local = dm * s_max + dg * u_max + 4 * kU * (m_norm * s_max + g_max * u_max) + 2 * kU * g_max * x_max;
      const double b = l1 * local;
      const Phasor p = board.phasor(j);
      const double err = std::max(std::abs(p.re - z.real()), std::abs(p.im - z.imag()));
      ASSERT_LE(err, b) << "sample " << n << " signal " << j;
      worst = std::max(worst, err);
      worst_ratio = std::max(worst_ratio, err / b);
      bound = std::max(bound, b);
    }
  }
  std::printf("board QSG vs double: max |dz| = %.3g (V or A), bound up to %.3g (l1 gain %.0f), largest ratio %.3f, "
              "%u retunes\n", worst, bound, l1, worst_ratio, board.retunes());
  EXPECT_GE(board.retunes(), 10u);
}

}  // namespace
}  // namespace svoc::board::core
