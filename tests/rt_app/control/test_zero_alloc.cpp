// The 20 kHz path never touches the heap: construct, then 10^5 controller steps through every mode
// (synchronising, normal, current limiting, estimator with one, two and three faulty phases, the
// centre frequency following an off-nominal grid, Q* tracking, setpoint changes, rejected setpoints,
// bad inputs, the island blocks: loops, trim fade, virtual inductance, resynchronisation) while a malloc
// guard counts heap calls.
#include <gtest/gtest.h>

#include "rt_app/control/controller.hpp"
#include "tests/support/malloc_guard.hpp"
#include "tests/support/test_common.hpp"
#include "tests/support/toy_plant.hpp"

namespace svoc::test {
namespace {

struct Visited {
  bool running = false, limiting = false, one = false, two = false, all = false, off_nominal = false;
  bool islanded = false, resync = false;
};

Visited RunSteps(control::Controller& c, int n_steps, std::size_t* mallocs) {
  ToyPlant plant;
  control::ControllerInputs in;
  control::ControllerOutputs out;
  Visited seen;
  // Everything above is constructed before the guard is armed.
  MallocGuard guard;
  c.SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  for (int k = 0; k < n_steps; ++k) {
    const double t = k * kTs;
    plant.grid_pu = {1.0, 1.0, 1.0};
    if (t > 1.0 && t < 2.5) plant.grid_pu[0] = 0.1;
    if (t > 3.0 && t < 3.8) plant.grid_pu = {1.0, 0.1, 0.1};
    if (t > 3.9 && t < 4.2) plant.grid_pu = {0.1, 0.1, 0.1};
    plant.f_hz = t > 4.3 ? 49.0 : 50.0;
    if (k == 90000) c.SetSetpoint(PowerSetpoint::Total(900.0, 300.0));
    if (k == 90001) c.SetSetpoint(PowerSetpoint::Total(std::nan(""), 0.0));  // rejected
    in.sample = static_cast<std::uint64_t>(k);
    in.t_s = t;
    for (int x = 0; x < 3; ++x) {
      in.v_pcc_v[x] = plant.v_c[x];
      in.i_inv_a[x] = plant.i_f[x];
      in.v_grid_v[x] = plant.Grid(x, t);
    }
    in.v_dc_v = (k == 50000) ? std::nan("") : 200.0;  // one bad sample
    // The breaker's auxiliary contact reports an island from 4.6 s (the toy plant stays on its grid:
    // only the code paths matter here), with a resynchronisation from 4.7 s.
    in.grid_breaker_closed = !(t > 4.6 && t < 4.9);
    c.SetResync(t > 4.7);
    c.Step(in, &out);
    plant.Step(out.v_inv_ref_v, out.gates_enabled);
    const auto& tel = c.telemetry();
    seen.running |= tel.mode == control::ControllerMode::kRunning;
    seen.limiting |= tel.limiting[0] || tel.limiting[1] || tel.limiting[2];
    seen.one |= tel.estimator == control::EstimatorMode::kOnePhase;
    seen.two |= tel.estimator == control::EstimatorMode::kTwoPhase;
    seen.all |= tel.estimator == control::EstimatorMode::kAllFaulty;
    seen.off_nominal |= std::abs(tel.freq_hz - 50.0) > 0.5;
    seen.islanded |= tel.islanded;
    seen.resync |= tel.resync_active;
  }
  *mallocs = guard.Count();
  return seen;
}

TEST(ZeroAllocation, SvocStepsThroughEveryModeWithoutHeapCalls) {
  auto c = control::MakeController(control::ControllerKind::kSvoc, ShippedParams());
  std::size_t mallocs = 1;
  const Visited v = RunSteps(*c, 100000, &mallocs);
  EXPECT_EQ(mallocs, 0u);
  EXPECT_TRUE(v.running);
  EXPECT_TRUE(v.limiting);
  EXPECT_TRUE(v.one);
  EXPECT_TRUE(v.two);
  EXPECT_TRUE(v.all);
  EXPECT_TRUE(v.off_nominal);
  EXPECT_TRUE(v.islanded);
  EXPECT_TRUE(v.resync);
  EXPECT_EQ(c->telemetry().bad_input_samples, 1u);
  EXPECT_EQ(c->telemetry().rejected_setpoints, 1u);
}

TEST(ZeroAllocation, BaselineAndNoEstimatorVariantsToo) {
  for (auto kind : {control::ControllerKind::kBaseline, control::ControllerKind::kSvocNoEstimator}) {
    auto c = control::MakeController(kind, ShippedParams());
    std::size_t mallocs = 1;
    const Visited v = RunSteps(*c, 100000, &mallocs);
    EXPECT_EQ(mallocs, 0u) << control::ControllerKindName(kind);
    EXPECT_TRUE(v.limiting) << control::ControllerKindName(kind);
  }
}

TEST(ZeroAllocation, GuardCountsHeapCalls) {
  // The guard itself must be able to fail.
  MallocGuard guard;
  auto* p = new std::vector<double>(100);
  delete p;
  EXPECT_GE(guard.Count(), 2u);
}

}  // namespace
}  // namespace svoc::test
