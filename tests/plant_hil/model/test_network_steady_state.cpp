// The N-branch network vs its analytic phasor solution (nodal analysis at 50 Hz), for 1, 2 and 4
// unequal inverter branches (different Lf, Rf, Cf, with and without line impedance), an unbalanced
// three-phase load plus a single-phase load, breaker closed and open (island), both solvers.
//
// As in test_plant_steady_state.cpp the legs are fed sampled and held (ZOH): the reference uses
// the hold's fundamental U*sinc(w*Ts/2)*exp(-j*w*Ts/2). The hold's ripple drives a current through
// each Lf of at most w*U*Ts^2/(2*pi*Lf) (4.5 mA for 72 V and 2 mH), which aliases onto the 50 Hz
// samples as an ABSOLUTE error: the 0.2 % / 0.2 deg tolerance of the single-branch test therefore
// needs currents well above 2 A or so. The drive below makes the inverters exchange a few amperes
// among themselves, so every branch current is >= 1.4 A (the smallest: the lone island inverter
// feeding phase c's 50 ohm load) and every other current or voltage larger relative to its error.
#include <gtest/gtest.h>

#include <vector>

#include "plant_hil/model/network_exact_stepper.hpp"
#include "tests/support/network_test_util.hpp"

namespace svoc::plant::test {
namespace {

struct NetCase {
  PlantSolverKind solver;
  int n;
  bool closed;
};

class NetworkSteadyState : public ::testing::TestWithParam<NetCase> {};

TEST_P(NetworkSteadyState, EverySlotMatchesTheAnalyticPhasorsWithin0p2PercentAnd0p2Deg) {
  const NetCase c = GetParam();
  MicrogridPlant plant(TestMicrogrid(c.n, c.closed), PlantSolverOptions{c.solver, 12.5e-6});
  const NetworkParams& p = plant.params();
  const NetworkLayout& lay = plant.layout();
  const double w = 2.0 * kPi * p.grid_hz;
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  // Settle 1 s from rest: the slowest modes (Lf circulation, Lg-Cg behind the open breaker) decay
  // with time constants <= 40 ms.
  const long settle = std::lround(1.0 / p.ts_s);
  for (long k = 0; k < settle; ++k) {
    ASSERT_EQ(plant.Step(SampledBranches(u, c.n, w, plant.t_s())), StepStatus::kOk);
  }
  const int n = static_cast<int>(std::lround(1.0 / (p.grid_hz * p.ts_s)));  // one period
  std::vector<std::vector<double>> sig(lay.states(), std::vector<double>(n));
  const double t0 = plant.t_s();
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < lay.states(); ++i) sig[i][k] = plant.stepper().state()(i);
    ASSERT_EQ(plant.Step(SampledBranches(u, c.n, w, plant.t_s())), StepStatus::kOk);
    if (!c.closed) {
      for (int ph = 0; ph < kPhases; ++ph) ASSERT_EQ(plant.Measure().i_breaker_a[ph], 0.0);
    }
  }
  const PhasorSet e = NominalGridPhasors(PlantParams{});
  double worst_amp = 0.0, worst_deg = 0.0;
  int compared = 0;
  for (int ph = 0; ph < kPhases; ++ph) {
    BranchPhasors uz{};
    for (int k = 0; k < c.n; ++k) uz[k] = ZohFundamental(u[k][ph], w, p.ts_s);
    const SlotPhasors ref = SolveNetworkPhaseSteadyState(plant.model(), ph, uz, e[ph], w);
    for (int s = 0; s < lay.slots; ++s) {
      const std::vector<double>& x = sig[lay.Index(ph, s)];
      if (std::abs(ref[s]) == 0.0) {  // a disconnected load phase
        for (double v : x) ASSERT_EQ(v, 0.0) << "slot " << s << " phase " << ph;
        continue;
      }
      const std::complex<double> got = Fundamental(x, t0, p.ts_s, w);
      const double amp = std::abs(std::abs(got) / std::abs(ref[s]) - 1.0);
      const double deg = std::abs(std::arg(got / ref[s])) / kDeg;
      EXPECT_LT(amp, 2e-3) << "slot " << s << " phase " << ph << " |got| " << std::abs(got)
                           << " |want| " << std::abs(ref[s]);
      EXPECT_LT(deg, 0.2) << "slot " << s << " phase " << ph;
      worst_amp = std::max(worst_amp, amp);
      worst_deg = std::max(worst_deg, deg);
      ++compared;
    }
  }
  EXPECT_GE(compared, 3 * (lay.slots - 2));  // every live slot but the disconnected load phases
  RecordProperty("worst_amplitude_error", std::to_string(worst_amp));
  RecordProperty("worst_phase_error_deg", std::to_string(worst_deg));
  std::printf("[ figures ] %s N=%d %s: worst %.4f %% / %.4f deg over %d phasors\n", plant.stepper().name(),
              c.n, c.closed ? "closed" : "open", 100.0 * worst_amp, worst_deg, compared);
}

INSTANTIATE_TEST_SUITE_P(
    Topologies, NetworkSteadyState,
    ::testing::Values(NetCase{PlantSolverKind::kExact, 1, true}, NetCase{PlantSolverKind::kExact, 1, false},
                      NetCase{PlantSolverKind::kExact, 2, true}, NetCase{PlantSolverKind::kExact, 2, false},
                      NetCase{PlantSolverKind::kExact, 4, true}, NetCase{PlantSolverKind::kExact, 4, false},
                      NetCase{PlantSolverKind::kArkode, 1, true}, NetCase{PlantSolverKind::kArkode, 1, false},
                      NetCase{PlantSolverKind::kArkode, 2, true}, NetCase{PlantSolverKind::kArkode, 2, false},
                      NetCase{PlantSolverKind::kArkode, 4, true}, NetCase{PlantSolverKind::kArkode, 4, false}),
    [](const auto& pinfo) {
      return std::string(pinfo.param.solver == PlantSolverKind::kExact ? "Exact" : "Arkode") + "N" +
             std::to_string(pinfo.param.n) + (pinfo.param.closed ? "Closed" : "Island");
    });

// One branch without a line, breaker closed: the nodal solution is the single-inverter formula.
TEST(NetworkSteadyState, OneBranchNodalSolutionIsTheSingleInverterFormula) {
  PlantParams p;
  p.load[1] = LoadParams{true, 40.0, 15e-3};
  const NetworkModel m(NetworkFromPlant(p));
  const double w = 2.0 * kPi * p.grid_hz;
  const PhasorSet u = InverterPhasors(72.0, 3.0), e = NominalGridPhasors(p);
  for (int ph = 0; ph < kPhases; ++ph) {
    const PhaseSteadyState a = SolvePhaseSteadyState(p, ph, u[ph], e[ph], w);
    const SlotPhasors b = SolveNetworkPhaseSteadyState(m, ph, BranchPhasors{u[ph]}, e[ph], w);
    EXPECT_LT(std::abs(b[kIf] - a.i_f), 1e-12 * std::abs(a.i_f));
    EXPECT_LT(std::abs(b[kVpcc] - a.v_pcc), 1e-12 * std::abs(a.v_pcc));
    EXPECT_LT(std::abs(b[kIg] - a.i_g), 1e-12 * std::abs(a.i_g));
    EXPECT_LT(std::abs(b[kIload] - a.i_load), 1e-12 * std::abs(a.i_load));
  }
}

// Started in the analytic steady state (ZOH fundamental) the island stays on its trajectory: the
// deviation over a period is the hold's ripple only, below 0.5 % of each amplitude.
TEST(NetworkSteadyState, IslandStartedInSteadyStateStaysOnTheAnalyticTrajectory) {
  MicrogridPlant plant(TestMicrogrid(4, false), PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  const double w = 2.0 * kPi * plant.params().grid_hz, ts = plant.params().ts_s;
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  std::array<PhasorSet, kMaxBranches> uz{};
  for (int k = 0; k < 4; ++k) {
    for (int ph = 0; ph < kPhases; ++ph) uz[k][ph] = ZohFundamental(u[k][ph], w, ts);
  }
  plant.ResetToSteadyState(uz, 0.0);
  const PhasorSet e = NominalGridPhasors(PlantParams{});
  const int n = plant.layout().states();
  std::vector<double> max_err(n, 0.0), max_ref(n, 0.0);
  for (int k = 0; k < 400; ++k) {
    const NetworkState ref = NetworkSteadyStateAt(plant.model(), uz, e, w, plant.t_s());
    for (int i = 0; i < n; ++i) {
      max_err[i] = std::max(max_err[i], std::abs(plant.stepper().state()(i) - ref(i)));
      max_ref[i] = std::max(max_ref[i], std::abs(ref(i)));
    }
    ASSERT_EQ(plant.Step(SampledBranches(u, 4, w, plant.t_s())), StepStatus::kOk);
  }
  for (int i = 0; i < n; ++i) EXPECT_LE(max_err[i], 5e-3 * max_ref[i]) << "state " << i;
}

}  // namespace
}  // namespace svoc::plant::test
