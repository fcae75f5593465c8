// The plant step path does not touch the heap (ARKODE and exact steppers, the Plant facade, and the
// N-branch MicrogridPlant with its breaker and load operations).
#include <gtest/gtest.h>

#include "plant_hil/model/exact_stepper.hpp"
#include "plant_hil/solver/arkode_stepper.hpp"
#include "tests/support/malloc_guard.hpp"
#include "tests/support/network_test_util.hpp"
#include "tests/support/plant_test_util.hpp"

namespace svoc::plant::test {
namespace {

constexpr int kSteps = 10000;

PlantInputs InputsAt(int k, const PlantParams& p) {
  // Sinusoid with a gates-off window and a clamped window (all code paths of the step).
  PlantInputs in = SampledSinusoid(InverterPhasors(k > 5000 && k < 6000 ? 130.0 : 72.0, 3.0),
                                   Omega(p), k * p.ts_s, !(k > 7000 && k < 8000));
  return in;
}

template <typename Stepper>
std::size_t CountStepperAllocations() {
  PlantParams p;
  GridEmulator grid(p.grid_v_rms, p.grid_hz);
  Stepper s(p, grid);
  std::array<PlantInputs, 10> unused{};  // keep the input computation out of the guard's way
  (void)unused;
  int failures = 0;
  std::size_t count = 0;
  {
    svoc::test::MallocGuard guard;
    for (int k = 0; k < kSteps; ++k) {
      if (k == 3000) grid.Set(0, GridTarget{.amplitude_pu = 0.5, .ramp_s = 0.01}, s.t_s());
      failures += s.Step(InputsAt(k, p)) == StepStatus::kOk ? 0 : 1;
    }
    count = guard.Count();
  }
  EXPECT_EQ(failures, 0);
  return count;
}

TEST(PlantAllocation, ExactStepperStepDoesNotAllocate) {
  EXPECT_EQ(CountStepperAllocations<ExactPlantStepper>(), 0u);
}

TEST(PlantAllocation, ArkodeStepperStepDoesNotAllocate) {
  EXPECT_EQ(CountStepperAllocations<ArkodePlantStepper>(), 0u);
}

TEST(PlantAllocation, PlantFacadeStepAndMeasureDoNotAllocate) {
  for (PlantSolverKind kind : {PlantSolverKind::kArkode, PlantSolverKind::kExact}) {
    PlantParams p;
    Plant plant(p, PlantSolverOptions{kind, 12.5e-6});
    double sink = 0.0;
    int failures = 0;
    std::size_t count = 0;
    {
      svoc::test::MallocGuard guard;
      for (int k = 0; k < kSteps; ++k) {
        if (k == 2000) plant.grid().SetAll(GridTarget{.frequency_hz = 51.0, .ramp_s = 0.05}, plant.t_s());
        failures += plant.Step(InputsAt(k, p)) == StepStatus::kOk ? 0 : 1;
        sink += plant.Measure().i_inv_a[0];
      }
      plant.Reset();
      count = guard.Count();
    }
    EXPECT_EQ(failures, 0);
    EXPECT_EQ(count, 0u) << (kind == PlantSolverKind::kArkode ? "arkode" : "exact");
    EXPECT_TRUE(std::isfinite(sink));
  }
}

// Every path of the N-branch plant, inside the guard: steps of four branches, measurements, the
// breaker opening at its current zeros and closing out of phase, load steps and a contactor
// opening (each a re-discretisation for the exact solver: Eigen's matrix exponential on
// fixed-maximum-size matrices), a clamped and a gates-off branch (a new blocked-leg pattern).
TEST(PlantAllocation, MicrogridStepsMeasurementsBreakerAndLoadStepsDoNotAllocate) {
  for (PlantSolverKind kind : {PlantSolverKind::kArkode, PlantSolverKind::kExact}) {
    MicrogridPlant plant(TestMicrogrid(4, true), PlantSolverOptions{kind, 12.5e-6});
    const EventfulRun run(4);
    double sink = 0.0;
    int failures = 0;
    std::size_t count = 0;
    {
      svoc::test::MallocGuard guard;
      for (long k = 0; k < EventfulRun::kSamples; ++k) {
        failures += plant.Step(run.At(plant, k)) == StepStatus::kOk ? 0 : 1;
        const NetworkMeasurements m = plant.Measure();
        sink += m.v_bus_v[0] + plant.MeasureBranch(3).i_inv_a[1];
      }
      plant.OpenBreaker(Interrupt::kForced);
      plant.CloseBreaker();
      plant.RestoreInitialTopology();
      plant.Reset();
      count = guard.Count();
    }
    EXPECT_EQ(failures, 0);
    EXPECT_EQ(count, 0u) << plant.stepper().name();
    EXPECT_GT(plant.stepper().topology_changes(), 10u);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace svoc::plant::test
