// Grid emulator: amplitude step/ramp, frequency change with continuous phase, phase jump, a-b-c order.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "plant_hil/model/grid_emulator.hpp"

namespace svoc::plant {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kSqrt2 = std::numbers::sqrt2;

double WrapPi(double a) { return std::remainder(a, 2.0 * kPi); }

TEST(GridEmulator, NominalIsBalancedWithAbcPhaseOrder) {
  GridEmulator g(50.0, 50.0);
  EXPECT_NEAR(g.Voltage(0, 0.0), kSqrt2 * 50.0, 1e-12);
  // b lags a by 120 deg, c leads a by 120 deg (= lags by 240): e_b(t) = e_a(t - T/3), e_c = e_a(t - 2T/3).
  const double T = 0.02;
  for (double t = 0.0; t < 0.05; t += 0.00037) {
    EXPECT_NEAR(g.Voltage(1, t), g.Voltage(0, t - T / 3.0), 1e-9);
    EXPECT_NEAR(g.Voltage(2, t), g.Voltage(0, t - 2.0 * T / 3.0), 1e-9);
    EXPECT_NEAR(g.Voltage(0, t) + g.Voltage(1, t) + g.Voltage(2, t), 0.0, 1e-9);  // balanced
  }
  const GridPhaseStatus s = g.Status(1, 0.0);
  EXPECT_DOUBLE_EQ(s.amplitude_v_rms, 50.0);
  EXPECT_DOUBLE_EQ(s.frequency_hz, 50.0);
  EXPECT_NEAR(WrapPi(s.theta_rad - (-120.0 * kDeg)), 0.0, 1e-12);
  EXPECT_FALSE(s.ramping);
}

TEST(GridEmulator, AmplitudeStepActsOnOnePhaseAtTheGivenInstant) {
  GridEmulator g(50.0, 50.0);
  ASSERT_TRUE(g.Set(0, GridTarget{.amplitude_v_rms = 40.0}, 0.1));
  EXPECT_DOUBLE_EQ(g.Status(0, 0.1 - 1e-9).amplitude_v_rms, 50.0);
  EXPECT_DOUBLE_EQ(g.Status(0, 0.1).amplitude_v_rms, 40.0);
  EXPECT_NEAR(g.Voltage(0, 0.1), kSqrt2 * 40.0, 1e-9);  // t = 0.1 s is a positive peak of phase a
  EXPECT_DOUBLE_EQ(g.Status(1, 0.2).amplitude_v_rms, 50.0);
  ASSERT_TRUE(g.Set(2, GridTarget{.amplitude_pu = 0.1}, 0.1));
  EXPECT_DOUBLE_EQ(g.Status(2, 0.15).amplitude_v_rms, 5.0);
}

TEST(GridEmulator, AmplitudeRampIsLinearAndEnds) {
  GridEmulator g(50.0, 50.0);
  ASSERT_TRUE(g.Set(1, GridTarget{.amplitude_v_rms = 25.0, .ramp_s = 0.1}, 0.2));
  EXPECT_DOUBLE_EQ(g.Status(1, 0.2).amplitude_v_rms, 50.0);
  EXPECT_NEAR(g.Status(1, 0.25).amplitude_v_rms, 37.5, 1e-9);
  EXPECT_TRUE(g.Status(1, 0.25).ramping);
  EXPECT_NEAR(g.Status(1, 0.3).amplitude_v_rms, 25.0, 1e-12);
  EXPECT_FALSE(g.Status(1, 0.3).ramping);
  // A new target mid-ramp starts from the present value.
  ASSERT_TRUE(g.Set(1, GridTarget{.amplitude_v_rms = 50.0, .ramp_s = 0.1}, 0.25));
  EXPECT_NEAR(g.Status(1, 0.25).amplitude_v_rms, 37.5, 1e-9);
  EXPECT_NEAR(g.Status(1, 0.30).amplitude_v_rms, 43.75, 1e-9);
}

TEST(GridEmulator, FrequencyStepKeepsPhaseContinuous) {
  GridEmulator g(50.0, 50.0);
  const double t1 = 0.1003;  // not a zero crossing nor a peak
  const double theta_before = g.Status(0, t1).theta_rad;
  const double v_before = g.Voltage(0, t1);
  ASSERT_TRUE(g.Set(0, GridTarget{.frequency_hz = 55.0}, t1));
  EXPECT_NEAR(WrapPi(g.Status(0, t1).theta_rad - theta_before), 0.0, 1e-9);
  EXPECT_NEAR(g.Voltage(0, t1), v_before, 1e-9);
  // After the step the angle advances at 55 Hz from the same point.
  for (double dt : {1e-4, 3.3e-3, 0.05, 1.0}) {
    EXPECT_NEAR(WrapPi(g.Status(0, t1 + dt).theta_rad - theta_before - 2.0 * kPi * 55.0 * dt), 0.0, 1e-8);
  }
  EXPECT_DOUBLE_EQ(g.Status(0, t1 + 1e-3).frequency_hz, 55.0);
}

TEST(GridEmulator, FrequencyRampIntegratesTheAngleAnalytically) {
  GridEmulator g(50.0, 50.0);
  const double t1 = 0.0123, r = 0.2;
  const double th0 = g.Status(2, t1).theta_rad;
  ASSERT_TRUE(g.Set(2, GridTarget{.frequency_hz = 49.0, .ramp_s = r}, t1));
  for (double dt : {0.0, 0.05, 0.1, 0.2, 0.5}) {
    const double s = std::min(dt, r);
    const double integral = 50.0 * s - 1.0 * s * s / (2.0 * r) + 49.0 * (dt - s);
    EXPECT_NEAR(WrapPi(g.Status(2, t1 + dt).theta_rad - th0 - 2.0 * kPi * integral), 0.0, 1e-8) << dt;
  }
  EXPECT_NEAR(g.Status(2, t1 + 0.1).frequency_hz, 49.5, 1e-9);
  EXPECT_TRUE(g.Status(2, t1 + 0.1).ramping);
  // Numerical check of continuity: no jump in e(t) across sample instants of the ramp.
  double prev = g.Voltage(2, t1);
  for (double t = t1; t < t1 + r + 0.01; t += 1e-6) {
    const double v = g.Voltage(2, t);
    EXPECT_LT(std::abs(v - prev), kSqrt2 * 50.0 * 2.0 * kPi * 50.0 * 1e-6 * 1.01);
    prev = v;
  }
}

TEST(GridEmulator, PhaseJumpShiftsOnlyTheChosenPhase) {
  GridEmulator g(50.0, 50.0);
  const double t1 = 0.2;
  const double a0 = g.Status(0, t1).theta_rad, b0 = g.Status(1, t1).theta_rad;
  ASSERT_TRUE(g.Set(1, GridTarget{.phase_jump_deg = -30.0}, t1));
  EXPECT_NEAR(WrapPi(g.Status(1, t1).theta_rad - b0 + 30.0 * kDeg), 0.0, 1e-9);
  EXPECT_NEAR(g.Status(1, t1).phase_offset_deg, -30.0, 1e-9);
  EXPECT_NEAR(WrapPi(g.Status(0, t1).theta_rad - a0), 0.0, 1e-12);
  EXPECT_NEAR(g.Voltage(1, t1), kSqrt2 * 50.0 * std::cos(b0 - 30.0 * kDeg), 1e-9);
  // Ramped jump: half-way after half the ramp.
  ASSERT_TRUE(g.Set(0, GridTarget{.phase_jump_deg = 10.0, .ramp_s = 0.01}, t1));
  EXPECT_NEAR(g.Status(0, t1 + 0.005).phase_offset_deg, 5.0, 1e-9);
}

TEST(GridEmulator, InvalidTargetsAreRejectedAndChangeNothing) {
  GridEmulator g(50.0, 50.0);
  EXPECT_FALSE(g.Set(3, GridTarget{.amplitude_v_rms = 10.0}, 0.0));
  EXPECT_FALSE(g.Set(0, GridTarget{.amplitude_v_rms = -1.0}, 0.0));
  EXPECT_FALSE(g.Set(0, GridTarget{.amplitude_v_rms = 10.0, .amplitude_pu = 0.5}, 0.0));
  EXPECT_FALSE(g.Set(0, GridTarget{.frequency_hz = 0.0}, 0.0));
  EXPECT_FALSE(g.Set(0, GridTarget{.phase_jump_deg = std::nan("")}, 0.0));
  EXPECT_FALSE(g.Set(0, GridTarget{.amplitude_v_rms = 10.0, .ramp_s = -1.0}, 0.0));
  EXPECT_DOUBLE_EQ(g.Status(0, 1.0).amplitude_v_rms, 50.0);
  g.Set(0, GridTarget{.amplitude_v_rms = 10.0, .frequency_hz = 60.0}, 0.0);
  g.ResetToNominal();
  EXPECT_DOUBLE_EQ(g.Status(0, 1.0).amplitude_v_rms, 50.0);
  EXPECT_DOUBLE_EQ(g.Status(0, 1.0).frequency_hz, 50.0);
}

}  // namespace
}  // namespace svoc::plant
