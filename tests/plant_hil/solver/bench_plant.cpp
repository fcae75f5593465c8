// bench_plant: cost of one 50 us plant macro step (Google Benchmark), single-inverter plant and the
// N-branch plant per N (argument N: 1 = the single inverter as a network, 2 and 4 = the unequal
// test microgrid with line impedances, bus loads, breaker closed), and the exact solver's one-off
// re-discretisation of a phase after a topology change.
//   bench_plant --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "plant_hil/model/exact_stepper.hpp"
#include "plant_hil/model/network_exact_stepper.hpp"
#include "plant_hil/solver/arkode_stepper.hpp"
#include "plant_hil/solver/microgrid.hpp"
#include "plant_hil/solver/network_arkode_stepper.hpp"
#include "plant_hil/solver/plant.hpp"
#include "tests/support/network_test_util.hpp"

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

NetworkParams BenchNetwork(int n) {
  return n == 1 ? NetworkFromPlant(PlantParams{}) : test::TestMicrogrid(n, true);
}

NetworkInputs BranchSines(double t, int n) {
  NetworkInputs in;
  for (int k = 0; k < n; ++k) in.branch[k] = Sine(t);
  return in;
}

template <typename Stepper, typename... Args>
void BM_NetworkStepper(benchmark::State& state, Args... args) {
  const int n = static_cast<int>(state.range(0));
  const NetworkParams p = BenchNetwork(n);
  GridEmulator grid(p.grid_v_rms, p.grid_hz);
  Stepper s(p, grid, args...);
  for (auto _ : state) {
    const StepStatus st = s.Step(BranchSines(s.t_s(), n));
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(s.state().data());
  }
}

void BM_NetworkExactStep(benchmark::State& state) { BM_NetworkStepper<NetworkExactStepper>(state); }
void BM_NetworkArkodeStep(benchmark::State& state) {
  BM_NetworkStepper<NetworkArkodeStepper>(state, 12.5e-6);
}

void BM_MicrogridArkodeStepAndMeasure(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  MicrogridPlant plant(BenchNetwork(n), PlantSolverOptions{PlantSolverKind::kArkode, 12.5e-6});
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.Step(BranchSines(plant.t_s(), n)));
    NetworkMeasurements m = plant.Measure();
    benchmark::DoNotOptimize(m);
  }
}

// One topology change of one phase (a load value toggled: one matrix exponential of the phase's
// augmented system, (slots + N + 2)^2, plus the cache invalidation). Paid once per breaker pole,
// contactor or load-value change, never per step.
void BM_NetworkExactRediscretisePhase(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const NetworkParams p = BenchNetwork(n);
  GridEmulator grid(p.grid_v_rms, p.grid_hz);
  NetworkExactStepper s(p, grid);
  const LoadParams a = p.load[0].phase[0];
  LoadParams b = a;
  b.r_ohm *= 1.5;
  bool flip = false;
  for (auto _ : state) {
    flip = !flip;
    benchmark::DoNotOptimize(s.SetLoad(0, 0, flip ? b : a));
  }
  state.counters["discretisations"] = static_cast<double>(s.discretisations());
}

BENCHMARK(BM_ArkodeStep);
BENCHMARK(BM_ArkodeStep25us);
BENCHMARK(BM_ExactStep);
BENCHMARK(BM_PlantFacadeArkodeStepAndMeasure);
BENCHMARK(BM_NetworkExactStep)->Arg(1)->Arg(2)->Arg(4);
BENCHMARK(BM_NetworkArkodeStep)->Arg(1)->Arg(2)->Arg(4);
BENCHMARK(BM_MicrogridArkodeStepAndMeasure)->Arg(1)->Arg(2)->Arg(4);
BENCHMARK(BM_NetworkExactRediscretisePhase)->Arg(1)->Arg(2)->Arg(4);

}  // namespace

BENCHMARK_MAIN();
