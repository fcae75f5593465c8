// bench_plant: cost of one 50 us plant macro step (Google Benchmark).
//   bench_plant --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "model/exact_stepper.hpp"
#include "solver/arkode_stepper.hpp"
#include "solver/plant.hpp"

namespace {

using namespace svoc::plant;

PlantInputs Sine(double t) {
  const double w = 2.0 * std::numbers::pi * 50.0;
  PlantInputs in;
  for (int ph = 0; ph < kPhases; ++ph) {
    in.u_inv_v[ph] = 72.0 * std::cos(w * t + 0.05 - ph * 2.0 * std::numbers::pi / 3.0);
  }
  return in;
}

template <typename Stepper, typename... Args>
void BM_Stepper(benchmark::State& state, Args... args) {
  PlantParams p;
  GridEmulator grid(p.grid_v_rms, p.grid_hz);
  Stepper s(p, grid, args...);
  for (auto _ : state) {
    const StepStatus st = s.Step(Sine(s.t_s()));
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(s.state().data());
  }
}

void BM_ArkodeStep(benchmark::State& state) { BM_Stepper<ArkodePlantStepper>(state, 12.5e-6); }
void BM_ArkodeStep25us(benchmark::State& state) { BM_Stepper<ArkodePlantStepper>(state, 25e-6); }
void BM_ExactStep(benchmark::State& state) { BM_Stepper<ExactPlantStepper>(state); }

void BM_PlantFacadeArkodeStepAndMeasure(benchmark::State& state) {
  Plant plant(PlantParams{}, PlantSolverOptions{PlantSolverKind::kArkode, 12.5e-6});
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.Step(Sine(plant.t_s())));
    PlantMeasurements m = plant.Measure();
    benchmark::DoNotOptimize(m);
  }
}

BENCHMARK(BM_ArkodeStep);
BENCHMARK(BM_ArkodeStep25us);
BENCHMARK(BM_ExactStep);
BENCHMARK(BM_PlantFacadeArkodeStepAndMeasure);

}  // namespace

BENCHMARK_MAIN();
