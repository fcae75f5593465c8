// Voltage regulator with current limiting and anti-windup; current loop.
#include <gtest/gtest.h>

#include "rt_app/control/nested_loop.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using control::VoltageRegulator;

struct SaturationRun {
  double worst_ref = 0.0;        // largest |limited reference| seen, A peak
  double worst_integrator = 0.0; // largest |X| seen, A peak
  double leave_s = -1.0;         // time from the reversal until no longer limiting
};

SaturationRun Saturate(control::LoopParams lp) {
  VoltageRegulator reg(lp, kTs);
  SaturationRun r;
  const Complex big{60.0, 0.0};     // 60 V deficit for 1 s: deep in the limit
  const Complex reversed{-2.0, 0.0}; // then a small opposite error, kp*2 V = 0.5 A: unsaturated
  const int n_sat = static_cast<int>(1.0 / kTs);
  for (int k = 0; k < n_sat + static_cast<int>(0.5 / kTs); ++k) {
    const bool after = k >= n_sat;
    const auto res = reg.Step(after ? reversed : big, Complex{0.0, 0.0});
    r.worst_ref = std::max(r.worst_ref, std::abs(res.i_tot_dq));
    r.worst_integrator = std::max(r.worst_integrator, std::abs(reg.integrator()));
    if (after && !res.limiting && r.leave_s < 0) r.leave_s = (k - n_sat) * kTs;
  }
  return r;
}

TEST(AntiWindup, ReferenceNeverExceedsLimitIntegratorBoundedAndLeavesSaturationWithin2ms) {
  const auto p = ShippedParams();
  const double i_max_pk = std::sqrt(2.0) * p.loop.i_max_rms_a;
  const SaturationRun r = Saturate(p.loop);
  EXPECT_LE(r.worst_ref, i_max_pk * (1 + 1e-12));
  // Steady state under saturation: k_aw (|I_u| - Imax) = ki |E| and X = I_u - kp E, so
  // |X| <= Imax + (ki/k_aw + kp) |E| (with |E| = 60 V).
  const double bound = i_max_pk + (p.loop.ki_v / p.loop.k_aw + p.loop.kp_v) * 60.0;
  EXPECT_LE(r.worst_integrator, bound);
  ASSERT_GE(r.leave_s, 0.0) << "never left saturation";
  EXPECT_LE(r.leave_s, 2e-3);
}

TEST(AntiWindup, WithoutBackCalculationTheIntegratorWindsUpAndRecoveryIsSlow) {
  // The contrast that shows the anti-windup term is what gives the fast recovery above.
  auto lp = ShippedParams().loop;
  lp.k_aw = 0.0;
  const SaturationRun r = Saturate(lp);
  EXPECT_GT(r.worst_integrator, 1000.0);  // ki * 60 V * 1 s = 18 kA of wound-up state
  EXPECT_TRUE(r.leave_s < 0 || r.leave_s > 0.1);
}

TEST(AntiWindup, LimitedCurrentPointsMostlyAlongMinusQForAVoltageDeficit) {
  // A d-axis voltage deficit under saturation is met with mostly reactive (lagging, -q) current.
  const auto p = ShippedParams();
  VoltageRegulator reg(p.loop, kTs);
  VoltageRegulator::Result res{};
  for (int k = 0; k < 20000; ++k) res = reg.Step(Complex{60.0, 0.0}, Complex{0.0, 0.0});
  ASSERT_TRUE(res.limiting);
  EXPECT_LT(res.i_tot_dq.imag(), -0.8 * std::abs(res.i_tot_dq));
}

TEST(CurrentReference, InstantaneousBackstopClamp) {
  VoltageRegulator::Result r{Complex{100.0, 0.0}, Complex{14.0, 0.0}, 1.0, false};
  const double i = control::CurrentReference(r, 0.25, 10.0, Complex{1.0, 0.0}, 14.14);
  EXPECT_DOUBLE_EQ(i, 14.14);
}

TEST(CurrentLoop, ProportionalWithVoltageFeedForward) {
  EXPECT_DOUBLE_EQ(control::CurrentLoop(5.0, 3.0, 40.0, 12.0), 40.0 + 24.0);
}

}  // namespace
}  // namespace svoc::test
