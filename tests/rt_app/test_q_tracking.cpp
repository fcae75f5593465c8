// Q* tracking by the reference-amplitude trim (q_tracking.hpp), and the moving rms (moving_rms.hpp).
#include <gtest/gtest.h>

#include "control/moving_rms.hpp"
#include "control/q_tracking.hpp"
#include "test_common.hpp"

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
    qt.Step(amp, q, q_set, {false, false, false});
  }
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(plant.Q(qt.trim()[x]), q_set[x], 1.0) << x;
  EXPECT_NEAR(qt.trim()[0], 36.0 / 1500.0, 1e-3);
}

TEST(QTracking, HoldsOutsideTheVoltageBandSoTheSupportStays) {
  const auto p = ShippedParams();
  QTracking qt(p.qtrack, p.v_n_rms, 1000.0 / 3, kTs);
  const double v_pk = std::sqrt(2.0) * 50.0;
  const Abc sagged{0.93 * v_pk, 1.06 * v_pk, v_pk};  // a, b outside +-5 %
  for (int k = 0; k < 20000; ++k) qt.Step(sagged, {240.0, -200.0, 0.0}, {0.0, 0.0, 0.0}, {false, false, false});
  EXPECT_DOUBLE_EQ(qt.trim()[0], 0.0);
  EXPECT_DOUBLE_EQ(qt.trim()[1], 0.0);
}

TEST(QTracking, AFaultyPhaseTakesTheHealthyMeanAndTheTrimIsClamped) {
  const auto p = ShippedParams();
  QTracking qt(p.qtrack, p.v_n_rms, 1000.0 / 3, kTs);
  const double v_pk = std::sqrt(2.0) * 50.0;
  const Abc amp{v_pk, v_pk, v_pk};
  // Q far below Q* for long: the trims run into their clamp; phase a is faulty.
  for (int k = 0; k < 200000; ++k) qt.Step(amp, {0.0, 0.0, 0.0}, {0.0, 300.0, 100.0}, {true, false, false});
  EXPECT_DOUBLE_EQ(qt.trim()[1], p.qtrack.trim_max_pu);
  EXPECT_DOUBLE_EQ(qt.trim()[2], p.qtrack.trim_max_pu);
  EXPECT_DOUBLE_EQ(qt.trim()[0], p.qtrack.trim_max_pu);  // the healthy phases' mean
  // Every phase faulty: all hold.
  const Abc before = qt.trim();
  qt.Step(amp, {0.0, 0.0, 0.0}, {-300.0, -300.0, -300.0}, {true, true, true});
  EXPECT_EQ(qt.trim(), before);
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
