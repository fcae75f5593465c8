// ARKODE ERKStep vs the exact discretisation, and the energy balance, over a 1 s run with steps:
// inverter amplitude/phase steps, a grid amplitude step, a grid frequency ramp, a phase jump, a
// clamped interval and a gates-off interval (diode commutation and blocking).
#include <gtest/gtest.h>

#include <vector>

#include "plant_hil/solver/arkode_stepper.hpp"
#include "tests/support/plant_test_util.hpp"

namespace svoc::plant::test {
namespace {

// Open-loop scenario, identical for any plant it drives. Events at sample instants.
class StepScenario {
 public:
  explicit StepScenario(const PlantParams& p) : p_(p), w_(Omega(p)) {}
  // Applies the grid events due at sample k and returns the inputs for step k.
  PlantInputs At(Plant& plant, long k) const {
    const double t = plant.t_s();
    if (k == Sample(0.40)) plant.grid().Set(0, GridTarget{.amplitude_pu = 0.9}, t);
    if (k == Sample(0.50)) plant.grid().SetAll(GridTarget{.frequency_hz = 50.5, .ramp_s = 0.1}, t);
    if (k == Sample(0.75)) plant.grid().Set(2, GridTarget{.phase_jump_deg = 20.0}, t);
    double amp = 72.0, ang = 3.0;
    if (k >= Sample(0.20)) amp = 80.0;                 // inverter amplitude step
    if (k >= Sample(0.30)) ang = 8.0;                  // inverter phase step
    if (k >= Sample(0.60) && k < Sample(0.65)) amp = 130.0;  // clamped (> vdc_half = 100 V)
    const bool gates = !(k >= Sample(0.85) && k < Sample(0.90));
    // Inverter frequency follows the nominal (open loop); angle relative to phase a of the grid.
    return SampledSinusoid(InverterPhasors(amp, ang), w_, t, gates);
  }
  long Sample(double t) const { return std::lround(t / p_.ts_s); }

 private:
  PlantParams p_;
  double w_;
};

TEST(PlantSolvers, ArkodeMatchesExactDiscretisationWithin1e3Relative) {
  PlantParams p;
  Plant ark(p, PlantSolverOptions{PlantSolverKind::kArkode, 12.5e-6});
  Plant ex(p, PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  const StepScenario sc(p);
  std::array<double, kStates> max_err{}, max_abs{};
  bool saw_clamp = false, saw_blocked = false;
  const long n = sc.Sample(1.0);
  for (long k = 0; k < n; ++k) {
    ASSERT_EQ(ark.Step(sc.At(ark, k)), StepStatus::kOk) << "k=" << k;
    ASSERT_EQ(ex.Step(sc.At(ex, k)), StepStatus::kOk) << "k=" << k;
    const StateVector& xa = ark.stepper().state();
    const StateVector& xe = ex.stepper().state();
    for (int i = 0; i < kStates; ++i) {
      max_err[i] = std::max(max_err[i], std::abs(xa(i) - xe(i)));
      max_abs[i] = std::max(max_abs[i], std::abs(xe(i)));
    }
    saw_clamp = saw_clamp || ex.Measure().clamp_active[0];
    saw_blocked = saw_blocked || ex.stepper().last_drive().mode[0] == LegMode::kBlocked;
  }
  EXPECT_TRUE(saw_clamp);
  EXPECT_TRUE(saw_blocked);
  for (int i = 0; i < kStates; ++i) {
    EXPECT_LT(max_err[i] / max_abs[i], 1e-3) << "state " << i << " max err " << max_err[i];
    RecordProperty("rel_err_state_" + std::to_string(i), std::to_string(max_err[i] / max_abs[i]));
  }
}

// Energy delivered by the sources = change in stored energy + dissipated energy (within 0.5 % of
// the energy throughput |E_inv| + |E_grid|), for both integrators.
class PlantEnergy : public ::testing::TestWithParam<PlantSolverKind> {};

TEST_P(PlantEnergy, SourceEnergyEqualsStoredChangePlusDissipation) {
  PlantParams p;
  Plant plant(p, PlantSolverOptions{GetParam(), 12.5e-6});
  const StepScenario sc(p);
  const long n = sc.Sample(1.0);
  for (long k = 0; k < n; ++k) ASSERT_EQ(plant.Step(sc.At(plant, k)), StepStatus::kOk);
  const EnergyAccount& e = plant.energy();
  const double throughput = std::abs(e.inverter_j) + std::abs(e.grid_j);
  EXPECT_GT(e.dissipated_j, 100.0);  // ~3 x 100 W load for 1 s: the balance is not trivial
  EXPECT_LT(std::abs(e.Residual()), 5e-3 * throughput)
      << "E_inv=" << e.inverter_j << " E_grid=" << e.grid_j << " dW=" << e.stored_j - e.stored_initial_j
      << " E_diss=" << e.dissipated_j;
  RecordProperty("energy_residual_rel", std::to_string(e.Residual() / throughput));
}

INSTANTIATE_TEST_SUITE_P(Solvers, PlantEnergy,
                         ::testing::Values(PlantSolverKind::kExact, PlantSolverKind::kArkode),
                         [](const auto& pinfo) {
                           return std::string(pinfo.param == PlantSolverKind::kExact ? "Exact" : "Arkode");
                         });

TEST(PlantSolvers, NonFiniteCommandIsRejectedWithoutAdvancing) {
  PlantParams p;
  for (PlantSolverKind kind : {PlantSolverKind::kExact, PlantSolverKind::kArkode}) {
    Plant plant(p, PlantSolverOptions{kind, 12.5e-6});
    PlantInputs in;
    in.u_inv_v[1] = std::nan("");
    EXPECT_EQ(plant.Step(in), StepStatus::kBadInput);
    EXPECT_EQ(plant.Measure().sample, 0u);
    in.u_inv_v[1] = 0.0;
    EXPECT_EQ(plant.Step(in), StepStatus::kOk);
    EXPECT_EQ(plant.Measure().sample, 1u);
  }
}

TEST(PlantSolvers, ArkodeRejectsAnInternalStepThatDoesNotDivideTs) {
  PlantParams p;
  GridEmulator g(p.grid_v_rms, p.grid_hz);
  EXPECT_THROW(ArkodePlantStepper(p, g, 15e-6), std::invalid_argument);
  EXPECT_NO_THROW(ArkodePlantStepper(p, g, 25e-6));
}

}  // namespace
}  // namespace svoc::plant::test
