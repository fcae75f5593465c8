// Q* tracking by the reference-amplitude trim (q_tracking.hpp), and the moving rms (moving_rms.hpp).
#include <gtest/gtest.h>

#include "rt_app/control/moving_rms.hpp"
#include "rt_app/control/q_tracking.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using control::Abc;
using control::QTracking;

// A stiff grid seen through the droop: Q = q0 + g * trim (var), g = dQ/d(trim).
struct Plant {
  double q0, g;
  double Q(double trim) const { return q0 + g * trim; }
};

TEST(QTracking, IntegratesTheTrimUntilQEqualsQStarInsideTheBand) {
  const auto p = ShippedParams();
  QTracking qt(p.qtrack, p.v_n_rms, 1000.0 / 3, kTs);
  const Plant plant{-36.0, 1500.0};  // -36 var at Q* = 0 (the PCC capacitance), 1500 var per unit trim
  const double v_pk = std::sqrt(2.0) * 50.0;
  const Abc amp{v_pk, 1.02 * v_pk, 0.97 * v_pk};  // all inside +-5 %
  const Abc q_set{0.0, 150.0, -150.0};
  for (int k = 0; k < static_cast<int>(2.0 / kTs); ++k) {
    const Abc& tr = qt.trim();
    const Abc q{plant.Q(tr[0]), plant.Q(tr[1]), plant.Q(tr[2])};
    qt.Step(amp, q, q_set, {false, false, false}, {false, false, false});
  }
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(plant.Q(qt.trim()[x]), q_set[x], 1.0) << x;
  EXPECT_NEAR(qt.trim()[0], 36.0 / 1500.0, 1e-3);
}

TEST(QTracking, HoldsOutsideTheVoltageBandSoTheSupportStays) {
  const auto p = ShippedParams();
  QTracking qt(p.qtrack, p.v_n_rms, 1000.0 / 3, kTs);
  const double v_pk = std::sqrt(2.0) * 50.0;
  const Abc sagged{0.93 * v_pk, 1.06 * v_pk, v_pk};  // a, b outside +-5 %
  for (int k = 0; k < 20000; ++k) qt.Step(sagged, {240.0, -200.0, 0.0}, {0.0, 0.0, 0.0}, {false, false, false}, {false, false, false});
  EXPECT_DOUBLE_EQ(qt.trim()[0], 0.0);
  EXPECT_DOUBLE_EQ(qt.trim()[1], 0.0);
}

TEST(QTracking, AFaultyPhaseTakesTheHealthyMeanAndTheTrimIsClamped) {
  const auto p = ShippedParams();
  QTracking qt(p.qtrack, p.v_n_rms, 1000.0 / 3, kTs);
  const double v_pk = std::sqrt(2.0) * 50.0;
  const Abc amp{v_pk, v_pk, v_pk};
  // Q far below Q* for long: the trims run into their clamp; phase a is faulty.
  for (int k = 0; k < 200000; ++k) qt.Step(amp, {0.0, 0.0, 0.0}, {0.0, 300.0, 100.0}, {true, false, false}, {false, false, false});
  EXPECT_DOUBLE_EQ(qt.trim()[1], p.qtrack.trim_max_pu);
  EXPECT_DOUBLE_EQ(qt.trim()[2], p.qtrack.trim_max_pu);
  EXPECT_DOUBLE_EQ(qt.trim()[0], p.qtrack.trim_max_pu);  // the healthy phases' mean
  // Every phase faulty: all hold.
  const Abc before = qt.trim();
  qt.Step(amp, {0.0, 0.0, 0.0}, {-300.0, -300.0, -300.0}, {true, true, true}, {false, false, false});
  EXPECT_EQ(qt.trim(), before);
}

// A current-limited phase is not voltage-controlled: its Q is what the limiter leaves (a 2.5 Hz step:
// ~-160 var for ~170 ms), not what the trim sets. Integrating it winds the trim up; the hold keeps the
// trim the steady state needed, so Q is at Q* as soon as the limiter releases.
TEST(QTracking, HoldsWhileTheCurrentLimiterActsAndForTheHoldTimeAfterSoItDoesNotWindUp) {
  const auto p = ShippedParams();
  ASSERT_GT(p.qtrack.limit_hold_s, 0.0);
  const Plant plant{-36.0, 1500.0};
  const double v_pk = std::sqrt(2.0) * 50.0;
  const Abc amp{v_pk, v_pk, v_pk};
  const Abc q_set{0.0, 0.0, 0.0};
  const auto n = [](double s) { return static_cast<int>(std::lround(s / kTs)); };
  // Phase a reports its limiter, phase b sees the same Q without the flag (what the trim did before).
  QTracking qt(p.qtrack, p.v_n_rms, 1000.0 / 3, kTs);
  const auto run = [&](double seconds, bool limited) {
    for (int k = 0; k < n(seconds); ++k) {
      const Abc& tr = qt.trim();
      const double q_a = limited ? -160.0 : plant.Q(tr[0]);
      const double q_b = limited ? -160.0 : plant.Q(tr[1]);
      qt.Step(amp, {q_a, q_b, plant.Q(tr[2])}, q_set, {false, false, false}, {limited, false, false});
    }
  };
  run(2.0, false);
  const double settled = qt.trim()[0];
  EXPECT_NEAR(plant.Q(settled), 0.0, 0.5);
  run(0.17, true);
  EXPECT_DOUBLE_EQ(qt.trim()[0], settled) << "held while limited";
  // The unflagged phase wound up: k_q * 160/333 * 0.17 s of trim, ~1500 var per unit.
  const double wound = 1500.0 * p.qtrack.k_q * 160.0 / (1000.0 / 3) * 0.17;
  EXPECT_NEAR(plant.Q(qt.trim()[1]), wound, 0.02 * wound);
  EXPECT_GT(plant.Q(qt.trim()[1]), 50.0);
  // After the release: still held for limit_hold_s, then integrating again.
  run(p.qtrack.limit_hold_s - 2 * kTs, false);
  EXPECT_DOUBLE_EQ(qt.trim()[0], settled) << "held for limit_hold_s after the release";
  EXPECT_NEAR(plant.Q(qt.trim()[0]), 0.0, 0.5);
  // Perturb the plant's offset: the trim moves once the hold has run out.
  const Abc before = qt.trim();
  for (int k = 0; k < n(0.01); ++k) qt.Step(amp, {20.0, 0.0, 0.0}, q_set, {false, false, false}, {false, false, false});
  EXPECT_LT(qt.trim()[0], before[0]);
}

TEST(MovingRms, SinusoidGivesAmplitudeOverRoot2AndNoDriftOverLongRuns) {
  control::MovingRms rms(400);  // one 50 Hz cycle at 20 kHz
  double r = 0.0;
  for (int k = 0; k < 400; ++k) r = rms.Step(14.0 * std::cos(kW50 * k * kTs + 0.3));
  EXPECT_NEAR(r, 14.0 / std::sqrt(2.0), 1e-9);
  for (int k = 0; k < 2000000; ++k) r = rms.Step(k % 2 ? 3.0 : -3.0);
  EXPECT_NEAR(r, 3.0, 1e-12);
  // A step from zero: the mean over the samples seen so far, then over the window.
  control::MovingRms step(400);
  EXPECT_DOUBLE_EQ(step.Step(2.0), 2.0);
  step.Reset();
  for (int k = 0; k < 400; ++k) step.Step(0.0);
  for (int k = 0; k < 100; ++k) r = step.Step(2.0);
  EXPECT_NEAR(r, 2.0 * std::sqrt(100.0 / 400.0), 1e-12);
}

}  // namespace
}  // namespace svoc::test
