// N-branch network: ARKODE ERKStep vs the exact discretisation and the energy balance over a run
// through every topology change (EventfulRun), the RHS vs the state-space matrices, and the exact
// stepper re-discretising only on a topology change.
#include <gtest/gtest.h>

#include <vector>

#include "plant_hil/model/network_exact_stepper.hpp"
#include "tests/support/network_test_util.hpp"

namespace svoc::plant::test {
namespace {

class NetworkSolvers : public ::testing::TestWithParam<int> {};

TEST_P(NetworkSolvers, ArkodeMatchesExactDiscretisationWithin1e3RelativeThroughEveryEvent) {
  const int n = GetParam();
  const NetworkParams p = TestMicrogrid(n, true);
  MicrogridPlant ark(p, PlantSolverOptions{PlantSolverKind::kArkode, 12.5e-6});
  MicrogridPlant ex(p, PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  const EventfulRun run(n, Interrupt::kForced);
  const int ns = ex.layout().states();
  std::vector<double> max_err(ns, 0.0), max_abs(ns, 0.0);
  bool saw_open = false, saw_clamp = false, saw_blocked = false;
  for (long k = 0; k < EventfulRun::kSamples; ++k) {
    ASSERT_EQ(ark.Step(run.At(ark, k)), StepStatus::kOk) << "k=" << k;
    ASSERT_EQ(ex.Step(run.At(ex, k)), StepStatus::kOk) << "k=" << k;
    for (int i = 0; i < ns; ++i) {
      max_err[i] = std::max(max_err[i], std::abs(ark.stepper().state()(i) - ex.stepper().state()(i)));
      max_abs[i] = std::max(max_abs[i], std::abs(ex.stepper().state()(i)));
    }
    saw_open = saw_open || ex.Measure().breaker[2] == PoleState::kOpen;
    saw_clamp = saw_clamp || ex.Measure().branch[0].clamp_active[0];
    saw_blocked = saw_blocked || (n >= 2 && ex.stepper().last_drive()[1].mode[0] == LegMode::kBlocked);
  }
  EXPECT_TRUE(saw_open);
  EXPECT_TRUE(saw_clamp);
  EXPECT_EQ(saw_blocked, n >= 2);
  EXPECT_TRUE(ex.Measure().breaker_closed);
  double worst = 0.0;
  for (int i = 0; i < ns; ++i) {
    if (max_abs[i] == 0.0) continue;  // a slot that never carried anything (unused load phase)
    EXPECT_LT(max_err[i] / max_abs[i], 1e-3) << "state " << i << " max err " << max_err[i];
    worst = std::max(worst, max_err[i] / max_abs[i]);
  }
  RecordProperty("worst_rel_err", std::to_string(worst));
  std::printf("[ figures ] N=%d ARKODE vs exact: worst max|err|/max|x| = %.2e\n", n, worst);
}

INSTANTIATE_TEST_SUITE_P(Branches, NetworkSolvers, ::testing::Values(1, 2, 4),
                         [](const auto& pinfo) { return "N" + std::to_string(pinfo.param); });

// Energy from the inverters and the grid = change in stored energy + dissipated + removed by
// switching (breaker closing out of phase, load contactor, load value step), within 0.5 % of the
// throughput, for both integrators.
class NetworkEnergyBalance : public ::testing::TestWithParam<PlantSolverKind> {};

TEST_P(NetworkEnergyBalance, SourceEnergyEqualsStoredChangePlusDissipationPlusSwitching) {
  MicrogridPlant plant(TestMicrogrid(4, true), PlantSolverOptions{GetParam(), 12.5e-6});
  const EventfulRun run(4);
  for (long k = 0; k < EventfulRun::kSamples; ++k) ASSERT_EQ(plant.Step(run.At(plant, k)), StepStatus::kOk);
  const NetworkEnergy& e = plant.energy();
  const double throughput = std::abs(e.inverter_j) + std::abs(e.grid_j);
  EXPECT_GT(e.dissipated_j, 100.0);  // ~ 4 x 100 W of loads for 1 s: the balance is not trivial
  EXPECT_GT(e.switching_j, 1e-3);    // the out-of-phase closing did cost something
  EXPECT_LT(std::abs(e.Residual()), 5e-3 * throughput)
      << "E_inv=" << e.inverter_j << " E_grid=" << e.grid_j << " dW=" << e.stored_j - e.stored_initial_j
      << " E_diss=" << e.dissipated_j << " E_sw=" << e.switching_j;
  RecordProperty("energy_residual_rel", std::to_string(e.Residual() / throughput));
  std::printf("[ figures ] %s: residual %.2e of %.1f J throughput, switching %.3f J\n",
              plant.stepper().name(), e.Residual() / throughput, throughput, e.switching_j);
}

INSTANTIATE_TEST_SUITE_P(Solvers, NetworkEnergyBalance,
                         ::testing::Values(PlantSolverKind::kExact, PlantSolverKind::kArkode),
                         [](const auto& pinfo) {
                           return std::string(pinfo.param == PlantSolverKind::kExact ? "Exact" : "Arkode");
                         });

// The RHS used by ARKODE is the state-space model the exact stepper discretises, in every
// topology (pole closed / open, Cg > 0 / = 0, loads on / off, legs blocked); and the stored
// energy's rate is source power minus losses.
TEST(NetworkModel, DerivativeEqualsStateSpaceModelInEveryTopology) {
  for (double cg : {20e-6, 0.0}) {
    NetworkParams p = TestMicrogrid(4, true);
    p.grid.cg_f = cg;
    NetworkModel m(p);
    const NetworkLayout& lay = m.layout();
    for (PoleState pole : {PoleState::kClosed, PoleState::kOpen}) {
      for (unsigned mask : {0U, 0b0101U, 0b1111U}) {
        NetworkDrive d{};
        for (int k = 0; k < 4; ++k) {
          for (int ph = 0; ph < kPhases; ++ph) {
            d[k].u_v[ph] = 30.0 * std::sin(1.0 + k + 3.0 * ph);
            d[k].mode[ph] = ((mask >> k) & 1U) != 0U ? LegMode::kBlocked : LegMode::kDriven;
          }
        }
        for (int ph = 0; ph < kPhases; ++ph) {
          m.set_breaker(ph, pole);
          std::array<double, kMaxSlots> x{}, dx{};
          for (int s = 0; s < lay.slots; ++s) x[s] = m.SlotActive(ph, s) ? 10.0 * std::sin(2.0 + s + ph) : 0.0;
          const double e = 55.0;
          m.PhaseDerivative(ph, x.data(), d, e, dx.data());
          PhaseSystem sys;
          m.BuildPhaseSystem(ph, mask, &sys);
          for (int s = 0; s < lay.slots; ++s) {
            double ref = sys.be(s) * e;
            for (int j = 0; j < lay.slots; ++j) ref += sys.a(s, j) * x[j];
            for (int k = 0; k < 4; ++k) ref += sys.bu(s, k) * d[k].u_v[ph];
            EXPECT_NEAR(dx[s], ref, 1e-9 * (1.0 + std::abs(ref))) << "slot " << s << " cg " << cg;
          }
        }
        // dW/dt = x' . grad W = sum u*i_f + e*i_g - losses, over the whole state.
        // A blocked leg's current is held at exactly 0 by the plant (diode commutation).
        NetworkState xs = NetworkState::Zero(lay.states()), dxs(lay.states());
        for (int ph = 0; ph < kPhases; ++ph) {
          for (int s = 0; s < lay.slots; ++s) {
            if (m.SlotActive(ph, s)) xs(lay.Index(ph, s)) = 10.0 * std::sin(2.0 + s + 5.0 * ph);
          }
          for (int k = 0; k < 4; ++k) {
            if (((mask >> k) & 1U) != 0U) xs(lay.Index(ph, lay.i_f[k])) = 0.0;
          }
          m.PhaseDerivative(ph, xs.data() + lay.Index(ph, 0), d, 55.0, dxs.data() + lay.Index(ph, 0));
        }
        double p_inv = 0.0;
        for (int k = 0; k < 4; ++k) {
          for (int ph = 0; ph < kPhases; ++ph) {
            if (d[k].mode[ph] != LegMode::kBlocked) p_inv += d[k].u_v[ph] * xs(lay.Index(ph, lay.i_f[k]));
          }
        }
        const double eps = 1e-7;
        const double dw = (m.StoredEnergy(xs + eps * dxs) - m.StoredEnergy(xs - eps * dxs)) / (2 * eps);
        const double balance = p_inv + m.GridPower(xs, {55.0, 55.0, 55.0}) - m.DissipatedPower(xs);
        EXPECT_NEAR(dw, balance, 1e-6 * std::abs(balance) + 1e-6) << "mask " << mask << " cg " << cg;
      }
    }
  }
}

// The exact stepper discretises once per phase at construction, then only when a phase's topology
// changes (and once per new blocked-leg pattern); steps in between reuse the matrices.
TEST(NetworkExact, RediscretisesOnlyWhenTheTopologyChanges) {
  const NetworkParams p = TestMicrogrid(2, true);
  GridEmulator g(p.grid_v_rms, p.grid_hz);
  NetworkExactStepper s(p, g);
  EXPECT_EQ(s.discretisations(), 3u);
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  const double w = 2.0 * kPi * 50.0;
  for (int k = 0; k < 2000; ++k) ASSERT_EQ(s.Step(SampledBranches(u, 2, w, s.t_s())), StepStatus::kOk);
  EXPECT_EQ(s.discretisations(), 3u);
  ASSERT_TRUE(s.OpenBreaker(Interrupt::kForced));
  EXPECT_EQ(s.discretisations(), 6u);  // three poles
  ASSERT_TRUE(s.SetLoad(0, 2, LoadParams{true, 30.0, 8e-3}));
  EXPECT_EQ(s.discretisations(), 7u);  // one phase
  for (int k = 0; k < 2000; ++k) {
    NetworkInputs in = SampledBranches(u, 2, w, s.t_s());
    in.branch[1].gates_enabled = k < 1000;  // branch 2's legs block: one new pattern per phase
    ASSERT_EQ(s.Step(in), StepStatus::kOk);
  }
  EXPECT_EQ(s.discretisations(), 10u);
  EXPECT_EQ(s.topology_changes(), 4u);
}

}  // namespace
}  // namespace svoc::plant::test
