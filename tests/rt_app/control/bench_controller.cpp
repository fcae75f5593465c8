// One controller Step (S-VOC with all loops and the estimator active; also the baseline), fed by the
// toy plant so the signals are realistic. Run: build/tests/rt_app/control/bench_controller
//   --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>

#include "rt_app/control/controller.hpp"
#include "tests/support/test_common.hpp"
#include "tests/support/toy_plant.hpp"

namespace {

using namespace svoc;

// Records 2 s of closed-loop inputs (0.5-2 s with phase a faulted so the estimator and limiter are
// active), then times the controller alone on replayed inputs.
std::vector<control::ControllerInputs> RecordInputs(control::ControllerKind kind, bool fault) {
  auto c = control::MakeController(kind, test::ShippedParams());
  c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  test::ToyPlant plant;
  std::vector<control::ControllerInputs> rec;
  control::ControllerOutputs out;
  for (int k = 0; k < 40000; ++k) {
    control::ControllerInputs in;
    plant.grid_pu = {fault && k * test::kTs > 0.5 ? 0.1 : 1.0, 1.0, 1.0};
    in = plant.Measure(static_cast<std::uint64_t>(k));
    c->Step(in, &out);
    plant.Step(out.v_inv_ref_v, out.gates_enabled);
    rec.push_back(in);
  }
  return rec;
}

void BM_Step(benchmark::State& state, control::ControllerKind kind, bool fault) {
  const auto rec = RecordInputs(kind, fault);
  auto c = control::MakeController(kind, test::ShippedParams());
  c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  control::ControllerOutputs out;
  std::size_t k = 0;
  std::uint64_t sample = 0;  // replayed inputs get a fresh, increasing sample counter
  auto step = [&](std::size_t i) {
    control::ControllerInputs in = rec[i];
    in.sample = sample++;
    c->Step(in, &out);
  };
  for (int i = 0; i < 20000; ++i) step(k++);  // past synchronisation, into the fault
  for (auto _ : state) {
    step(k);
    benchmark::DoNotOptimize(out);
    if (++k == rec.size()) k = 20000;
  }
  if (c->telemetry().trip.tripped()) state.SkipWithError("controller tripped: timing would be meaningless");
}

// Per-step latency distribution: times 10^5 single Steps with steady_clock (its own overhead, ~20 ns,
// is included) and reports p50 / p99 / p99.9 / max in ns as counters.
void BM_StepDistribution(benchmark::State& state) {
  const auto rec = RecordInputs(control::ControllerKind::kSvoc, true);
  auto c = control::MakeController(control::ControllerKind::kSvoc, test::ShippedParams());
  c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  control::ControllerOutputs out;
  std::vector<double> ns(100000);
  for (auto _ : state) {
    std::size_t k = 0;
    std::uint64_t sample = 0;
    for (int i = 0; i < 20000; ++i) {
      control::ControllerInputs in = rec[k++];
      in.sample = sample++;
      c->Step(in, &out);
    }
    for (double& d : ns) {
      control::ControllerInputs in = rec[k];
      in.sample = sample++;
      const auto t0 = std::chrono::steady_clock::now();
      c->Step(in, &out);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(out);
      d = std::chrono::duration<double, std::nano>(t1 - t0).count();
      if (++k == rec.size()) k = 20000;
    }
  }
  std::sort(ns.begin(), ns.end());
  auto pct = [&](double q) { return ns[static_cast<std::size_t>(q * double(ns.size() - 1))]; };
  state.counters["p50_ns"] = pct(0.5);
  state.counters["p99_ns"] = pct(0.99);
  state.counters["p999_ns"] = pct(0.999);
  state.counters["max_ns"] = ns.back();
  if (c->telemetry().trip.tripped()) state.SkipWithError("controller tripped: timing would be meaningless");
}
BENCHMARK(BM_StepDistribution)->Iterations(1)->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_Step, svoc_fault_estimator_limiting, control::ControllerKind::kSvoc, true);
BENCHMARK_CAPTURE(BM_Step, svoc_normal, control::ControllerKind::kSvoc, false);
BENCHMARK_CAPTURE(BM_Step, baseline_fault, control::ControllerKind::kBaseline, true);

}  // namespace

BENCHMARK_MAIN();
