// Averaged-inverter limits: leg voltage clamp at +-Vdc/2; gates off -> freewheeling diodes.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/plant_test_util.hpp"

namespace svoc::plant::test {
namespace {

class PlantLimits : public ::testing::TestWithParam<PlantSolverKind> {};

TEST_P(PlantLimits, LegVoltageIsClampedAtHalfDcLinkAndFlagged) {
  PlantParams p;
  Plant plant(p, PlantSolverOptions{GetParam(), 12.5e-6});
  Plant ref(p, PlantSolverOptions{GetParam(), 12.5e-6});
  PlantInputs in, in_ref;
  in.u_inv_v = {150.0, -150.0, 50.0};
  in_ref.u_inv_v = {100.0, -100.0, 50.0};
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(plant.Step(in), StepStatus::kOk);
    ASSERT_EQ(ref.Step(in_ref), StepStatus::kOk);
  }
  const PlantMeasurements m = plant.Measure();
  EXPECT_TRUE(m.clamp_active[0]);
  EXPECT_TRUE(m.clamp_active[1]);
  EXPECT_FALSE(m.clamp_active[2]);
  EXPECT_DOUBLE_EQ(m.u_leg_v[0], 100.0);
  EXPECT_DOUBLE_EQ(m.u_leg_v[1], -100.0);
  EXPECT_DOUBLE_EQ(m.u_leg_v[2], 50.0);
  EXPECT_DOUBLE_EQ(m.v_dc_v, 200.0);
  for (int i = 0; i < kStates; ++i) EXPECT_EQ(plant.stepper().state()(i), ref.stepper().state()(i));
  EXPECT_FALSE(ref.Measure().clamp_active[0]);
}

// Gates off with i_f = +-10 A: the conducting diode puts -sign(i_f)*Vdc/2 on the leg, so with the
// PCC voltage of the same sign as i_f (the current charges C) |di_f/dt| >= (Vdc/2)/Lf and the
// current reaches zero within Lf*I0/(Vdc/2) = 200 us, and no faster than Lf*I0/(Vdc/2 + max|v_pcc|).
// It then stays exactly zero while |v_pcc| < Vdc/2 (here the nominal grid, 70.7 V peak).
TEST_P(PlantLimits, GatesOffDrivesInverterCurrentToZeroAndKeepsItThere) {
  PlantParams p;
  for (auto& l : p.load) l.enabled = false;
  Plant plant(p, PlantSolverOptions{GetParam(), 12.5e-6});
  ASSERT_TRUE(plant.grid().SetAll(GridTarget{.amplitude_v_rms = 0.0}, 0.0));  // dead grid first
  const double i0 = 10.0;
  StateVector x0 = StateVector::Zero();
  x0(StateIndex(0, kIf)) = i0;
  x0(StateIndex(1, kIf)) = -i0;
  plant.Reset(x0);
  PlantInputs off;
  off.gates_enabled = false;
  const double vh = p.vdc_half_v;
  std::array<double, 2> t_zero{-1.0, -1.0};
  double vmax = 0.0;
  for (int k = 0; k < 40; ++k) {
    ASSERT_EQ(plant.Step(off), StepStatus::kOk);
    const PlantMeasurements m = plant.Measure();
    for (int ph = 0; ph < 2; ++ph) {
      if (t_zero[ph] < 0.0) vmax = std::max(vmax, std::abs(m.v_pcc_v[ph]));
      if (t_zero[ph] < 0.0 && m.i_inv_a[ph] == 0.0) t_zero[ph] = m.t_s;
      if (t_zero[ph] < 0.0) {
        EXPECT_GT(m.i_inv_a[ph] * (ph == 0 ? 1.0 : -1.0), 0.0);  // no reversal
      }
    }
    EXPECT_EQ(m.i_inv_a[2], 0.0);  // phase c started at zero: blocked throughout
  }
  for (int ph = 0; ph < 2; ++ph) {
    ASSERT_GT(t_zero[ph], 0.0) << "phase " << ph << " never reached zero";
    EXPECT_LE(t_zero[ph], p.lf_h * i0 / vh + p.ts_s) << "phase " << ph;  // detected at a step end
    EXPECT_GE(t_zero[ph], p.lf_h * i0 / (vh + vmax) - p.ts_s) << "phase " << ph;
  }
  // Bring the grid up (ramped, no LC ringing above Vdc/2) and stay off for 0.3 s: i_f == 0 exactly.
  ASSERT_TRUE(plant.grid().SetAll(GridTarget{.amplitude_v_rms = p.grid_v_rms, .ramp_s = 0.02}, plant.t_s()));
  double vpk = 0.0;
  for (int k = 0; k < 6000; ++k) {
    ASSERT_EQ(plant.Step(off), StepStatus::kOk);
    const PlantMeasurements m = plant.Measure();
    for (int ph = 0; ph < kPhases; ++ph) {
      ASSERT_EQ(m.i_inv_a[ph], 0.0) << "phase " << ph << " t=" << m.t_s;
      vpk = std::max(vpk, std::abs(m.v_pcc_v[ph]));
    }
  }
  EXPECT_GT(vpk, 70.0);  // the PCC is live (~ grid voltage), below the diode threshold of 100 V
  EXPECT_LT(vpk, vh);
}

// With the PCC above Vdc/2 the diodes rectify: i_f flows into the dc link (negative at positive
// v_pcc peaks) and returns to zero; the leg never drives.
TEST_P(PlantLimits, GatesOffRectifiesWhenPccExceedsHalfDcLink) {
  PlantParams p;
  for (auto& l : p.load) l.enabled = false;
  Plant plant(p, PlantSolverOptions{GetParam(), 12.5e-6});
  plant.grid().SetAll(GridTarget{.amplitude_v_rms = 0.0}, 0.0);
  plant.grid().SetAll(GridTarget{.amplitude_v_rms = 85.0, .ramp_s = 0.02}, 0.0);  // 120 V peak
  PlantInputs off;
  off.gates_enabled = false;
  double i_min = 0.0, i_max = 0.0;
  int zero_samples = 0;
  for (int k = 0; k < 4000; ++k) {
    ASSERT_EQ(plant.Step(off), StepStatus::kOk);
    const double i = plant.Measure().i_inv_a[0];
    const double v = plant.Measure().v_pcc_v[0];
    i_min = std::min(i_min, i);
    i_max = std::max(i_max, i);
    zero_samples += i == 0.0 ? 1 : 0;
    if (i < 0.0) {
      EXPECT_GT(v, 0.0);  // conducts into the upper rail only near positive peaks
    }
  }
  EXPECT_LT(i_min, -0.1);
  EXPECT_GT(i_max, 0.1);
  EXPECT_GT(zero_samples, 1000);  // blocked between the peaks
}

INSTANTIATE_TEST_SUITE_P(Solvers, PlantLimits,
                         ::testing::Values(PlantSolverKind::kExact, PlantSolverKind::kArkode),
                         [](const auto& pinfo) {
                           return std::string(pinfo.param == PlantSolverKind::kExact ? "Exact" : "Arkode");
                         });

}  // namespace
}  // namespace svoc::plant::test
