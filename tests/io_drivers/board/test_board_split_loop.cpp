// The board's half of the split (io_drivers/board/core/split_loop.hpp) against the controller's own
// per-phase inner loop in double (rt_app/control/nested_loop.hpp CurrentReference / CurrentLoop and
// controller.cpp's modulator), fed the same inputs: the host's reference at the exchange (V* and the
// slow current phasor of the oscillator, the limiter scale s), the same measurements every sample.
// The reference of the double loop is the exact rotation std::polar(theta0 + omega (n - n0) Ts); the
// board turns its float32 phasors by e^{j omega Ts} once per sample.
//
// Bound (first order in the unit roundoff u = 2^-24 of float32; derivation in
// docs/CONTROL_DESIGN.md section 13.6): after d rotations a phasor z is off by
//   |dz| <= |z| u (1 + 7 d)   (its own rounding u; per rotation <= 4u for e^{j theta}'s float value
//                              and 3u for the complex product),
// and the per-sample arithmetic adds, with e = Re V* - v_pcc, t = s kp_v e, w = i_ref - i, y = kp_i w:
//   d i_ref <= s kp_v (|dV| + 2u|v_pcc| + u(|V| + |v_pcc|) + 2u|e|) + |dA| + u(|t| + |A|) + u sqrt2 Imax
//   d v     <= kp_i (d i_ref + 2u|i| + u|i_ref| + 2u|w|) + 2u|v_pcc| + u|y|
//   d u_leg <= d v + 3u|v| + 2u|u_leg|            (modulator: 1/(Vdc/2), the product and the clamp)
// (the clamps are 1-Lipschitz and add only their limit's rounding). The test checks every sample
// against 1.05 x this bound (the 5 % covers the neglected second-order terms) and prints the largest
// ratio it saw.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>

#include "rt_app/control/nested_loop.hpp"
#include "io_drivers/board/core/split_loop.hpp"

namespace svoc::board::core {
namespace {

using Cd = std::complex<double>;
constexpr double kU = 1.0 / 16777216.0;  // 2^-24: float32 unit roundoff
constexpr double kTs = 50e-6, kKpV = 0.25, kKpI = 12.0, kImaxPk = 1.4142135623730951 * 10.0;  // config/svoc.toml

struct HostRef {  // one exchange's reference, in double (the host's values)
  std::uint64_t n0;
  double omega;
  Cd v0[3];       // V* at n0
  Cd i_slow[3];   // X + j w C_ff |v*| (sync frame)
  double s[3];    // limiter scale
};

SplitReference ToBoard(const HostRef& h) {
  SplitReference r;
  r.valid_from = h.n0;
  r.omega_rad_s = static_cast<float>(h.omega);
  for (int x = 0; x < 3; ++x) {
    const Cd u = h.v0[x] / std::abs(h.v0[x]);
    const Cd a = h.s[x] * h.i_slow[x] * u;
    r.ph[x] = {static_cast<float>(h.v0[x].real()), static_cast<float>(h.v0[x].imag()), static_cast<float>(a.real()),
               static_cast<float>(a.imag()), static_cast<float>(h.s[x] * kKpV)};
  }
  r.gate_enable = true;
  return r;
}

struct Ref {  // the double loop's result and the magnitudes its bound needs
  double u_leg, bound;
};

Ref DoubleLoop(const HostRef& h, int x, std::uint64_t n, double v_pcc, double i, double vdc) {
  const double d = static_cast<double>(n - h.n0);
  const double vm = std::abs(h.v0[x]);
  const Cd u = std::polar(1.0, std::arg(h.v0[x]) + h.omega * d * kTs);
  const Cd v_ref = vm * u;
  control::VoltageRegulator::Result r{h.i_slow[x], h.i_slow[x], h.s[x], h.s[x] < 1.0};
  const double e = v_ref.real() - v_pcc;
  const double i_ref = control::CurrentReference(r, kKpV, e, u, kImaxPk);
  const double v = control::CurrentLoop(i_ref, i, v_pcc, kKpI);
  const double half = 0.5 * vdc;
  const double m = std::clamp(v / half, -1.0, 1.0);
  const double u_leg = m * half;
  // The bound (header).
  const double a = std::abs(h.s[x] * h.i_slow[x]);
  const double rot = kU * (1.0 + 7.0 * d);
  const double kp = h.s[x] * kKpV, t = kp * e, w = i_ref - i, y = kKpI * w;
  const double di_ref = kp * (vm * rot + 2 * kU * std::abs(v_pcc) + kU * (vm + std::abs(v_pcc)) + 2 * kU * std::abs(e)) +
                        a * rot + kU * (std::abs(t) + a) + kU * kImaxPk;
  const double dv = kKpI * (di_ref + 2 * kU * std::abs(i) + kU * std::abs(i_ref) + 2 * kU * std::abs(w)) +
                    2 * kU * std::abs(v_pcc) + kU * std::abs(y);
  const double du = dv + 3 * kU * std::abs(v) + 2 * kU * std::abs(u_leg);
  return {u_leg, 1.05 * du};
}

SplitConfig Cfg(std::uint32_t hold = 64) {
  SplitConfig c;
  c.ts_s = static_cast<float>(kTs);
  c.kp_i = static_cast<float>(kKpI);
  c.i_max_pk_a = static_cast<float>(kImaxPk);
  c.max_hold_samples = hold;
  return c;
}

HostRef RandomRef(std::mt19937& g, std::uint64_t n0) {
  std::uniform_real_distribution<double> ph(-3.14159, 3.14159), vm(60.0, 80.0), ia(-12.0, 12.0), s(0.4, 1.0);
  HostRef h{n0, 2.0 * 3.141592653589793 * 50.3, {}, {}, {}};
  for (int x = 0; x < 3; ++x) {
    h.v0[x] = std::polar(vm(g), ph(g));
    h.i_slow[x] = {ia(g), ia(g)};
    h.s[x] = x == 0 ? 1.0 : s(g);  // phase a unlimited, b and c limited
  }
  return h;
}

// Exchanges at the classic-CAN rate (every 17 or 18 samples: 1145 Hz), 20 000 samples, random
// measurements around the reference so that both clamps (current reference, modulator) engage.
TEST(SplitLoop, MatchesTheControllersDoublePrecisionInnerLoopWithinTheFloat32Bound) {
  std::mt19937 g(20261222);
  std::normal_distribution<double> dv(0.0, 8.0), di(0.0, 1.5), dvdc(0.0, 5.0);
  SplitLoop loop(Cfg());
  HostRef h = RandomRef(g, 0);
  ASSERT_TRUE(loop.OnReference(ToBoard(h)));
  double worst_ratio = 0.0, worst_abs = 0.0, max_bound = 0.0;
  int clamped_m = 0, clamped_i = 0;
  std::uint64_t next = 17;
  for (std::uint64_t n = 0; n < 20000; ++n) {
    if (n == next) {
      h = RandomRef(g, n);
      ASSERT_TRUE(loop.OnReference(ToBoard(h)));
      next += (n / 17) % 2 ? 18 : 17;
    }
    double v_pcc[3], i[3];
    float fv[3], fi[3];
    const double vdc = 200.0 + dvdc(g);
    for (int x = 0; x < 3; ++x) {
      const double d = static_cast<double>(n - h.n0);
      v_pcc[x] = std::real(h.v0[x] * std::polar(1.0, h.omega * d * kTs)) + dv(g);
      i[x] = di(g) * 2.0;
      fv[x] = static_cast<float>(v_pcc[x]);
      fi[x] = static_cast<float>(i[x]);
    }
    const SplitOutput& o = loop.Step(n, fi, fv, static_cast<float>(vdc));
    ASSERT_FALSE(loop.stale()) << n;
    for (int x = 0; x < 3; ++x) {
      const Ref r = DoubleLoop(h, x, n, v_pcc[x], i[x], vdc);
      const double err = std::abs(static_cast<double>(o.u_leg_v[x]) - r.u_leg);
      ASSERT_LE(err, r.bound) << "sample " << n << " phase " << x;
      worst_ratio = std::max(worst_ratio, err / r.bound);
      worst_abs = std::max(worst_abs, err);
      max_bound = std::max(max_bound, r.bound);
      clamped_m += std::abs(o.m[x]) >= 1.0f;
      clamped_i += std::abs(o.i_ref_a[x]) >= static_cast<float>(kImaxPk);
    }
  }
  std::printf("split loop vs double: max |du| = %.3g V, largest bound %.3g V, largest |du|/bound = %.3f; "
              "modulator clamped %d, current clamped %d of 60000 phase-samples\n",
              worst_abs, max_bound, worst_ratio, clamped_m, clamped_i);
  EXPECT_GT(clamped_m, 100);  // both limits were exercised
  EXPECT_GT(clamped_i, 100);
  // The bound itself is below half the protocol's resolution of a voltage reference (q_V / 2 = 5 mV):
  // float32 on the board adds less than the per-sample link's own quantisation does.
  EXPECT_LT(max_bound, 0.005);
}

// A reference for a future sample takes over exactly there; one that arrives after its n0 is turned
// forward and then equals the one delivered in time (within the rotation's bound, d = 10).
TEST(SplitLoop, AReferenceTakesOverAtItsSampleAndALateOneIsTurnedForward) {
  std::mt19937 g(7);
  const HostRef h0 = RandomRef(g, 0), h1 = RandomRef(g, 40);
  SplitLoop in_time(Cfg()), late(Cfg());
  in_time.OnReference(ToBoard(h0));
  late.OnReference(ToBoard(h0));
  const float z[3] = {0.0f, 0.0f, 0.0f};
  for (std::uint64_t n = 0; n < 60; ++n) {
    if (n == 20) in_time.OnReference(ToBoard(h1));  // sent ahead, valid from 40
    if (n == 50) late.OnReference(ToBoard(h1));     // arrives 10 samples after its n0
    in_time.Step(n, z, z, 200.0f);
    late.Step(n, z, z, 200.0f);
    const double v_expected = std::real((n < 40 ? h0.v0[0] * std::polar(1.0, h0.omega * double(n) * kTs)
                                                : h1.v0[0] * std::polar(1.0, h1.omega * double(n - 40) * kTs)));
    EXPECT_NEAR(in_time.phase(0).v_re, v_expected, 80.0 * kU * (1 + 7.0 * 40)) << n;
    if (n >= 50) {
      EXPECT_NEAR(late.phase(0).v_re, in_time.phase(0).v_re, 2 * 80.0 * kU * (1 + 7.0 * 20)) << n;
    }
  }
}

// No new reference for max_hold_samples: stale, zero leg references, no gate request; an older
// reference than the one in force is refused.
TEST(SplitLoop, AReferenceNotRefreshedWithinTheHoldLimitIsStaleAndAnOlderOneIsRefused) {
  std::mt19937 g(3);
  SplitLoop loop(Cfg(/*hold=*/52));
  ASSERT_TRUE(loop.OnReference(ToBoard(RandomRef(g, 0))));
  const float z[3] = {0.0f, 0.0f, 0.0f};
  for (std::uint64_t n = 0; n <= 52; ++n) {
    EXPECT_TRUE(loop.Step(n, z, z, 200.0f).gate_request) << n;
    EXPECT_FALSE(loop.stale());
  }
  const SplitOutput& o = loop.Step(53, z, z, 200.0f);
  EXPECT_TRUE(loop.stale());
  EXPECT_FALSE(o.gate_request);
  EXPECT_EQ(o.u_leg_v[0], 0.0f);
  EXPECT_EQ(o.duty[1], 0.5f);
  EXPECT_EQ(loop.stale_samples(), 1u);
  ASSERT_TRUE(loop.OnReference(ToBoard(RandomRef(g, 60))));
  EXPECT_FALSE(loop.OnReference(ToBoard(RandomRef(g, 55))));
  loop.Step(60, z, z, 200.0f);
  EXPECT_FALSE(loop.stale());
}

}  // namespace
}  // namespace svoc::board::core

namespace svoc::board::core {
namespace {

// The latency D exceeds the exchange period (classic CAN 1 Mbit/s: D = 41 samples, an exchange every
// 39): the reference of the next exchange arrives before the previous one's n0. Both take over, each
// exactly at its own n0 (before, the later one replaced the pending one and the earlier was lost).
TEST(SplitLoop, ReferencesPipelineWhenTheLatencyExceedsTheExchangePeriod) {
  std::mt19937 g(11);
  const HostRef a = RandomRef(g, 41), b = RandomRef(g, 80), c = RandomRef(g, 119);
  SplitLoop loop(Cfg());
  const float z[3] = {0.0f, 0.0f, 0.0f};
  for (std::uint64_t n = 0; n <= 119; ++n) {
    if (n == 2) {
      ASSERT_TRUE(loop.OnReference(ToBoard(a)));
    }
    if (n == 30) {
      ASSERT_TRUE(loop.OnReference(ToBoard(b)));  // a still pending
    }
    if (n == 40) {
      ASSERT_TRUE(loop.OnReference(ToBoard(c)));  // a and b pending
    }
    loop.Step(n, z, z, 200.0f);
    if (n == 41) {
      EXPECT_EQ(loop.phase(0).v_re, ToBoard(a).ph[0].v_re);
    }
    if (n == 80) {
      EXPECT_EQ(loop.phase(1).v_im, ToBoard(b).ph[1].v_im);
    }
    if (n == 119) {
      EXPECT_EQ(loop.phase(2).a_re, ToBoard(c).ph[2].a_re);
    }
    EXPECT_EQ(loop.active(), n >= 41) << n;
  }
  EXPECT_EQ(loop.references(), 3u);
}

}  // namespace
}  // namespace svoc::board::core
