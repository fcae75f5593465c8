// The board's voltage regulator (io_drivers/board/core/board_regulator.hpp, the split's "regulator on
// the board" mode) in float32 against the controller's own double VoltageRegulator and
// CurrentReference (rt_app/control/nested_loop.hpp), fed the same inputs: V* at the sample, the QSG's
// v_pcc phasor, the instantaneous v_pcc, omega, the configured or the island's integral gain.
//
// Each sample the double regulator starts from the board's float integrator (Reset(x0)), so the test
// compares one sample's arithmetic: the current reference i_ref and the integrator after the step.
// Bound: a first-order running error analysis (Wilkinson) of the board's float32 expression, in the
// same order of operations: every float operation c = a op b carries
//   e_c = e_a + e_b + u|c|                    (+, -)
//   e_c = |a| e_b + |b| e_a + u|c|            (x)
//   e_c = (e_a + |c| e_b) / |b| + u|c|        (/)
//   e_c = e_a / (2 sqrt a) + u|c|             (sqrt)
// (and where the float and the double may decide the limit differently, s's error is that of mag / Imax)
// with u = 2^-24 and the inputs exact (the double gets the same float values), the parameters the
// board holds in float32 (ki_v e^{-j rot}, sqrt2 Imax) off by their own rounding u|p|; the limiter's scale
// s = Imax / mag (when limiting) carries (e_Imax + s e_mag) / mag + u s, the clamp is 1-Lipschitz.
// Checked against 1.05 x the bound (second-order terms) on 200 000 random samples, half of them near the
// reference (the limiter mostly idle), half anywhere (|V*| up to 1.6 pu, the phasor up to 620 V, v_pcc
// off it by up to 200 V: limiting).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <random>

#include "io_drivers/board/core/board_regulator.hpp"
#include "rt_app/control/frame.hpp"
#include "rt_app/control/nested_loop.hpp"

namespace svoc::board::core {
namespace {

constexpr double kU = 1.0 / 16777216.0;

// A value with its first-order absolute error bound.
struct T {
  double v, e;
};
T In(float x) { return {double(x), 0.0}; }
// A parameter the board holds as float32 while the controller holds the double: off by its rounding.
T Param(float x) { return {double(x), kU * std::fabs(double(x))}; }
T Add(T a, T b) { const double c = a.v + b.v; return {c, a.e + b.e + kU * std::fabs(c)}; }
T Sub(T a, T b) { const double c = a.v - b.v; return {c, a.e + b.e + kU * std::fabs(c)}; }
T Mul(T a, T b) { const double c = a.v * b.v; return {c, std::fabs(a.v) * b.e + std::fabs(b.v) * a.e + kU * std::fabs(c)}; }
T Div(T a, T b) { const double c = a.v / b.v; return {c, (a.e + std::fabs(c) * b.e) / std::fabs(b.v) + kU * std::fabs(c)}; }
T Sqrt(T a) { const double c = std::sqrt(a.v); return {c, (c > 0 ? a.e / (2.0 * c) : 0.0) + kU * c}; }

struct Bound {
  double i_ref, x_re, x_im;
};

// The board's expression (board_regulator.cpp, same order), with its error bounds.
Bound Analyse(const BoardRegulatorConfig& c, float x_re, float x_im, float v_re, float v_im, float z_re, float z_im,
              float v_pcc, float w, bool island) {
  const T vr = In(v_re), vi = In(v_im), zr = In(z_re), zi = In(z_im);
  const T vm = Sqrt(Add(Mul(vr, vr), Mul(vi, vi)));
  const T ur = Div(vr, vm), ui = Div(vi, vm);
  const T ed_re = Sub(vm, Add(Mul(zr, ur), Mul(zi, ui)));
  const T ed_q = Sub(Mul(zi, ur), Mul(zr, ui));
  const T ed_im{-ed_q.v, ed_q.e};  // the negation is exact
  const T e_inst = Sub(vr, In(v_pcc));
  const T f_im = Sub(vi, zi);
  const T ef_re = Add(Mul(e_inst, ur), Mul(f_im, ui)), ef_im = Sub(Mul(f_im, ur), Mul(e_inst, ui));
  const T sl_re = In(x_re), sl_im = Add(In(x_im), Mul(Mul(In(w), In(c.c_ff_f)), vm));
  const T kp = In(c.kp_v);
  const T t_re = Add(Mul(kp, ed_re), sl_re), t_im = Add(Mul(kp, ed_im), sl_im);
  const T tf_re = Add(Mul(kp, ef_re), sl_re), tf_im = Add(Mul(kp, ef_im), sl_im);
  const T m2a = Add(Mul(t_re, t_re), Mul(t_im, t_im)), m2b = Add(Mul(tf_re, tf_re), Mul(tf_im, tf_im));
  const T mag = Sqrt(m2a.v > m2b.v ? T{m2a.v, std::max(m2a.e, m2b.e)} : T{m2b.v, std::max(m2a.e, m2b.e)});
  const double imax = c.i_max_pk_a;
  // Near the limit the float's and the double's limiting decisions may differ; s is continuous there,
  // so the other branch is off by at most the error of mag / Imax.
  const bool near = std::fabs(mag.v - imax) <= mag.e + kU * imax;
  T s = mag.v > imax ? Div(Param(c.i_max_pk_a), mag) : T{1.0, 0.0};
  if (near) s.e = std::max(s.e, (mag.e + kU * imax) / mag.v + kU);
  const T ki_re = Param(island ? c.ki_island_re : c.ki_re), ki_im = Param(island ? c.ki_island_im : c.ki_im);
  const T aw = Mul(In(c.k_aw), Sub(s, T{1.0, 0.0}));
  const T ts = In(c.ts_s);
  const T dx_re = Mul(ts, Add(Sub(Mul(ki_re, ed_re), Mul(ki_im, ed_im)), Mul(aw, t_re)));
  const T dx_im = Mul(ts, Add(Add(Mul(ki_re, ed_im), Mul(ki_im, ed_re)), Mul(aw, t_im)));
  const T nx_re = Add(In(x_re), dx_re), nx_im = Add(In(x_im), dx_im);
  const T slow_inst = Sub(Mul(ur, sl_re), Mul(ui, sl_im));
  const T i = Mul(s, Add(Mul(kp, e_inst), slow_inst));
  return {i.e + kU * imax, nx_re.e, nx_im.e};
}

BoardRegulatorConfig Config() {  // config/svoc.toml's [controller.loop] and the island's ki_v
  BoardRegulatorConfig c;
  const std::complex<double> ki = std::polar(300.0, -75.0 * control::kPi / 180.0);
  const std::complex<double> kis = std::polar(50.0, -75.0 * control::kPi / 180.0);
  c.ts_s = 50e-6f;
  c.kp_v = 0.25f;
  c.ki_re = float(ki.real());
  c.ki_im = float(ki.imag());
  c.ki_island_re = float(kis.real());
  c.ki_island_im = float(kis.imag());
  c.k_aw = 2000.0f;
  c.c_ff_f = 20e-6f;
  c.i_max_pk_a = float(control::kSqrt2 * 10.0);
  return c;
}

TEST(BoardRegulator, MatchesTheControllersDoubleVoltageRegulatorWithinTheFloat32Bound) {
  const BoardRegulatorConfig c = Config();
  control::LoopParams lp;
  lp.kp_v = c.kp_v;
  lp.ki_v = 300.0;
  lp.ki_v_rotation_deg = 75.0;
  lp.k_aw = c.k_aw;
  lp.i_max_rms_a = 10.0;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ang(-control::kPi, control::kPi), mag(0.0, 1.6 * 325.27), dev(-200.0, 200.0),
      xs(-20.0, 20.0), wd(2.0 * control::kPi * 45.0, 2.0 * control::kPi * 55.0);
  BoardRegulator reg(c);
  double worst = 0.0;
  int limiting = 0;
  for (int n = 0; n < 200000; ++n) {
    const bool island = (n / 1000) % 2 == 1;
    const float v_re_f = float(std::polar(mag(rng), ang(rng)).real());
    const std::complex<double> vz = std::polar(mag(rng) + 1.0, ang(rng));
    const float v_re = v_re_f, v_im = float(vz.imag());
    // Every other sample near the reference (the limiter mostly idle), the others anywhere.
    const bool near = n % 2 == 0;
    const std::complex<double> zz = near ? std::complex<double>{v_re, v_im} * std::polar(1.0 + 0.02 * dev(rng) / 200.0, 0.02 * ang(rng))
                                         : std::polar(mag(rng) * 1.2, ang(rng));
    const float z_re = float(zz.real()), z_im = float(zz.imag());
    const float v_pcc = float(z_re + (near ? 0.05 : 1.0) * dev(rng));
    const float w = float(wd(rng));
    if (n % 7 == 0) reg.Reset();
    const float x0_re = reg.integrator_re(0), x0_im = reg.integrator_im(0);
    // The double regulator from the same state and the same float inputs.
    control::VoltageRegulator d(lp, double(c.ts_s));
    if (island) d.SetIntegral(50.0, 75.0);
    d.Reset({x0_re, x0_im});
    const control::Complex vref{v_re, v_im}, zv{z_re, z_im};
    const double vm = control::Mag(vref);
    const control::Complex u = control::UnitReference(vref);
    const control::Complex e_dq = control::Complex{vm, 0.0} - control::ToSync(zv, u);
    const control::Complex i_ff{0.0, double(w) * double(c.c_ff_f) * vm};
    const double e_inst = v_re - double(v_pcc);
    const control::Complex e_fast = control::ToSync(control::Complex{e_inst, double(v_im) - double(z_im)}, u);
    const control::VoltageRegulator::Result r = d.Step(e_dq, i_ff, e_fast);
    const double i_dbl = control::CurrentReference(r, d.kp(), e_inst, u, d.i_max_pk());
    const Bound b = Analyse(c, x0_re, x0_im, v_re, v_im, z_re, z_im, v_pcc, w, island);
    const float i_f = reg.Step(0, v_re, v_im, z_re, z_im, v_pcc, w, island);
    if (r.limiting) ++limiting;
    const double di = std::fabs(double(i_f) - i_dbl);
    const double dxr = std::fabs(double(reg.integrator_re(0)) - d.integrator().real());
    const double dxi = std::fabs(double(reg.integrator_im(0)) - d.integrator().imag());
    ASSERT_LE(di, 1.05 * b.i_ref + 1e-12) << "sample " << n;
    ASSERT_LE(dxr, 1.05 * b.x_re + 1e-12) << "sample " << n;
    ASSERT_LE(dxi, 1.05 * b.x_im + 1e-12) << "sample " << n;
    worst = std::max({worst, di / (b.i_ref + 1e-30), dxr / (b.x_re + 1e-30), dxi / (b.x_im + 1e-30)});
  }
  EXPECT_GT(limiting, 20000);   // the limiter and its anti-windup were exercised
  EXPECT_LT(limiting, 180000);  // and the unlimited path
  std::printf("BoardRegulator: largest error / bound %.3f over 200000 samples, %d limiting\n", worst, limiting);
}

TEST(BoardRegulator, ResetsItsIntegratorAndTakesTheIslandGainWhenAsked) {
  const BoardRegulatorConfig c = Config();
  BoardRegulator a(c), b(c);
  for (int n = 0; n < 20; ++n) {  // 1 ms: X ~ 3 A, below the limit (s = 1)
    (void)a.Step(1, 300.0f, 0.0f, 290.0f, 5.0f, 290.0f, 314.16f, false);
    (void)b.Step(1, 300.0f, 0.0f, 290.0f, 5.0f, 290.0f, 314.16f, true);
  }
  // A 10 V in-phase deficit: the integral grows along e^{-j 75 deg} E at ki_v (300 / 50 A/(V s)).
  const double ratio = std::hypot(a.integrator_re(1), a.integrator_im(1)) / std::hypot(b.integrator_re(1), b.integrator_im(1));
  EXPECT_NEAR(ratio, 6.0, 1e-4);
  EXPECT_EQ(a.scale(1), 1.0f);
  EXPECT_EQ(a.integrator_re(0), 0.0f);
  a.Reset();
  EXPECT_EQ(a.integrator_re(1), 0.0f);
  EXPECT_EQ(a.integrator_im(1), 0.0f);
}

}  // namespace
}  // namespace svoc::board::core
