// The 20 kHz path never touches the heap: construct, then 10^5 controller steps through every mode
// (synchronising, normal, current limiting, estimator with one, two and three faulty phases, the
// centre frequency following an off-nominal grid, Q* tracking, setpoint changes, rejected setpoints,
// bad inputs, the island blocks: loops, trim fade, virtual inductance, resynchronisation) while a malloc
// guard counts heap calls.
#include <gtest/gtest.h>

#include "rt_app/control/controller.hpp"
#include "rt_app/control/qsg.hpp"
#include "rt_app/control/split_host.hpp"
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

// The island blocks with the line-drop compensation on (a 0.1 ohm + 1 mH feeder).
control::ControllerParams WithLineDrop() {
  control::ControllerParams p = ShippedParams();
  p.island.ldc_r_ohm = 0.1;
  p.island.ldc_l_h = 1e-3;
  return p;
}

TEST(ZeroAllocation, SvocStepsThroughEveryModeWithoutHeapCalls) {
  auto c = control::MakeController(control::ControllerKind::kSvoc, WithLineDrop());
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
    auto c = control::MakeController(kind, WithLineDrop());
    std::size_t mallocs = 1;
    const Visited v = RunSteps(*c, 100000, &mallocs);
    EXPECT_EQ(mallocs, 0u) << control::ControllerKindName(kind);
    EXPECT_TRUE(v.limiting) << control::ControllerKindName(kind);
    EXPECT_TRUE(v.islanded) << control::ControllerKindName(kind);
    EXPECT_TRUE(v.resync) << control::ControllerKindName(kind);
  }
}

// The split's host half (split_host.hpp) in a closed loop on the toy plant: the board's part (its QSGs,
// the reference turned by e^{j w Ts} per sample, the inner loops) in double here, the host's Step every
// 7 samples with D = 16, through synchronisation, a phase-a fault (limiting, estimator) and lost
// feedback frames.
TEST(ZeroAllocation, SplitHostStepsAtTheExchangeWithoutHeapCalls) {
  const control::ControllerParams p = WithLineDrop();
  control::SplitHost host(control::ControllerKind::kSvoc, p, control::SplitTiming{7, 16, p.ts_s});
  ToyPlant plant;
  std::array<control::Qsg, 9> qsg{};
  for (auto& q : qsg) q = control::Qsg(p.qsg.k, p.qsg.k_dc, p.ts_s, 2.0 * control::kPi * p.f_n_hz, 0.06);
  control::SplitCommand cmd, pending;
  bool have = false, have_pending = false, limiting = false, running = false, estimator = false;
  control::AbcZ v_ref{}, a{};
  control::Abc gain{};
  control::Complex rot{1.0, 0.0};
  MallocGuard guard;
  host.controller().SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  for (int k = 0; k < 60000; ++k) {
    const double t = k * kTs;
    plant.grid_pu = {1.0, 1.0, 1.0};
    if (t > 1.5 && t < 2.5) plant.grid_pu[0] = 0.1;
    const control::ControllerInputs in = plant.Measure(static_cast<std::uint64_t>(k));
    const double w = have ? cmd.omega_rad_s : 2.0 * control::kPi * p.f_n_hz;
    control::AbcZ z[3];
    for (int x = 0; x < 3; ++x) {
      z[0][x] = qsg[x].Step(in.v_pcc_v[x], w);
      z[1][x] = qsg[3 + x].Step(in.i_inv_a[x], w);
      z[2][x] = qsg[6 + x].Step(in.v_grid_v[x], w);
    }
    if (k % 7 == 0) {
      control::SplitFeedback fb;
      fb.received = k % 700 != 350;  // every hundredth exchange lost
      fb.sample = static_cast<std::uint64_t>(k);
      fb.v_pcc = z[0];
      fb.i_inv = z[1];
      fb.v_grid = z[2];
      fb.v_dc_v = in.v_dc_v;
      host.Step(fb, &pending);
      have_pending = true;
    }
    if (have_pending && pending.valid_from == static_cast<std::uint64_t>(k)) {
      cmd = pending;
      have = true;
      have_pending = false;
      v_ref = cmd.v_ref;
      a = cmd.a;
      for (int x = 0; x < 3; ++x) gain[x] = cmd.scale[x] * host.kp_v();
      rot = std::polar(1.0, cmd.omega_rad_s * kTs);
    }
    control::Abc u{};
    const bool gates = have && cmd.gate_enable;
    for (int x = 0; x < 3 && gates; ++x) {
      const double i_ref = std::clamp(gain[x] * (v_ref[x].real() - in.v_pcc_v[x]) + a[x].real(),
                                      -control::kSqrt2 * p.loop.i_max_rms_a, control::kSqrt2 * p.loop.i_max_rms_a);
      u[x] = std::clamp(control::CurrentLoop(i_ref, in.i_inv_a[x], in.v_pcc_v[x], p.loop.kp_i), -100.0, 100.0);
      v_ref[x] *= rot;
      a[x] *= rot;
    }
    plant.Step(u, gates);
    const auto& tel = host.controller().telemetry();
    running |= tel.mode == control::ControllerMode::kRunning;
    limiting |= tel.limiting[0] || tel.limiting[1] || tel.limiting[2];
    estimator |= tel.estimator != control::EstimatorMode::kOff;
  }
  EXPECT_EQ(guard.Count(), 0u);
  EXPECT_TRUE(running);
  EXPECT_TRUE(limiting);
  EXPECT_TRUE(estimator);
  EXPECT_FALSE(host.controller().telemetry().trip.tripped());
  EXPECT_EQ(host.lost_feedback(), 60000u / 700u + 1u);
  EXPECT_EQ(host.exchanges(), (60000u + 6u) / 7u);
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
