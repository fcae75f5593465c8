// The N-branch plant with one inverter, no line, the breaker closed and the single-inverter plant's
// load (or none) IS today's plant: every measurement of a paper-like run equal with ==, both solvers.
// Since a step is a function of (state, inputs, grid), equal steps make any closed loop around the
// plant equal as well.
#include <gtest/gtest.h>

#include "plant_hil/model/exact_stepper.hpp"
#include "plant_hil/model/network_exact_stepper.hpp"
#include "tests/support/plant_test_util.hpp"

namespace svoc::plant::test {
namespace {

struct EqualityCase {
  PlantSolverKind solver;
  bool load;
  bool cg_on_bus = false;  // [plant.breaker] cg_side = "bus": Cg counted as bus capacitance
};

class NetworkOneInverter : public ::testing::TestWithParam<EqualityCase> {};

// Counts the fields that differ (each compared with ==).
int Differences(const PlantMeasurements& a, const PlantMeasurements& b) {
  int n = (a.sample != b.sample) + (a.t_s != b.t_s) + (a.v_dc_v != b.v_dc_v) +
          (a.gates_enabled != b.gates_enabled);
  for (int ph = 0; ph < kPhases; ++ph) {
    n += (a.i_inv_a[ph] != b.i_inv_a[ph]) + (a.v_pcc_v[ph] != b.v_pcc_v[ph]) +
         (a.v_grid_v[ph] != b.v_grid_v[ph]) + (a.i_grid_a[ph] != b.i_grid_a[ph]) +
         (a.i_load_a[ph] != b.i_load_a[ph]) + (a.u_leg_v[ph] != b.u_leg_v[ph]) +
         (a.clamp_active[ph] != b.clamp_active[ph]);
  }
  return n;
}

TEST_P(NetworkOneInverter, EveryMeasurementOfAPaperLikeRunEqualsTodaysPlantBitForBit) {
  PlantParams p;
  for (auto& l : p.load) l.enabled = GetParam().load;
  const PlantSolverOptions so{GetParam().solver, 12.5e-6};
  Plant today(p, so);
  NetworkParams np = NetworkFromPlant(p);
  if (GetParam().cg_on_bus) {
    np.bus_c_f = np.grid.cg_f;
    np.grid.cg_f = 0.0;
  }
  MicrogridPlant net(np, so);
  for (auto* g : {&today.grid(), &net.grid()}) g->ResetToNominal(PaperLikeRun::kT0);
  today.Reset(StateVector::Zero(), PaperLikeRun::kT0);
  net.Reset(PaperLikeRun::kT0);
  long differing_samples = 0;
  bool saw_clamp = false, saw_blocked = false;
  for (long k = 0; k < PaperLikeRun::kSamples; ++k) {
    PaperLikeRun::ApplyGridEvents(today, k);
    PaperLikeRun::ApplyGridEvents(net, k);
    const PlantInputs in = PaperLikeRun::Inputs(k, today.t_s());
    NetworkInputs nin;
    nin.branch[0] = in;
    ASSERT_EQ(today.Step(in), StepStatus::kOk);
    ASSERT_EQ(net.Step(nin), StepStatus::kOk);
    const PlantMeasurements a = today.Measure(), b = net.MeasureBranch(0);
    const NetworkMeasurements all = net.Measure();
    int d = Differences(a, b) + Differences(a, all.branch[0]);
    for (int ph = 0; ph < kPhases; ++ph) d += (all.v_bus_v[ph] != a.v_pcc_v[ph]);
    if (d != 0 && differing_samples++ == 0) ADD_FAILURE() << "first difference at sample " << k;
    saw_clamp = saw_clamp || a.clamp_active[0];
    saw_blocked = saw_blocked || today.stepper().last_drive().mode[1] == LegMode::kBlocked;
  }
  EXPECT_EQ(differing_samples, 0);
  EXPECT_TRUE(saw_clamp);    // the run went through every leg mode
  EXPECT_TRUE(saw_blocked);
  // And the states themselves: the first four slots of a phase block are [i_f, v_pcc, i_g, i_load].
  for (int ph = 0; ph < kPhases; ++ph) {
    for (int v = 0; v < kStatesPerPhase; ++v) {
      EXPECT_EQ(today.stepper().state()(StateIndex(ph, static_cast<StateVar>(v))),
                net.stepper().state()(net.layout().Index(ph, v)));
    }
  }
}

// The discretisations themselves are equal entry by entry (both leg modes, every phase).
TEST(NetworkOneInverter, ExactDiscretisationEqualsTodaysEntryByEntry) {
  PlantParams p;
  p.load[2].enabled = false;
  GridEmulator g(p.grid_v_rms, p.grid_hz);
  ExactPlantStepper today(p, g);
  NetworkExactStepper net(NetworkFromPlant(p), g);
  for (int ph = 0; ph < kPhases; ++ph) {
    for (unsigned blocked = 0; blocked < 2; ++blocked) {
      const auto& a = today.discrete(ph, blocked != 0);
      const auto& b = net.discrete(ph, blocked);
      ASSERT_EQ(b.n, kStatesPerPhase);
      for (int i = 0; i < kStatesPerPhase; ++i) {
        EXPECT_EQ(b.slot[i], i);
        for (int j = 0; j < kStatesPerPhase; ++j) EXPECT_EQ(a.ad(i, j), b.ad(i, j));
        EXPECT_EQ(a.bd0(i), b.bd(i, 0));
        EXPECT_EQ(a.g0(i), b.g0(i));
        EXPECT_EQ(a.g1(i), b.g1(i));
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    SolversAndLoads, NetworkOneInverter,
    ::testing::Values(EqualityCase{PlantSolverKind::kExact, true}, EqualityCase{PlantSolverKind::kExact, false},
                      EqualityCase{PlantSolverKind::kArkode, true}, EqualityCase{PlantSolverKind::kArkode, false},
                      EqualityCase{PlantSolverKind::kExact, true, true}, EqualityCase{PlantSolverKind::kArkode, true, true}),
    [](const auto& pinfo) {
      return std::string(pinfo.param.solver == PlantSolverKind::kExact ? "Exact" : "Arkode") +
             (pinfo.param.load ? "WithLoad" : "NoBusLoad") + (pinfo.param.cg_on_bus ? "CgOnBusSide" : "");
    });

}  // namespace
}  // namespace svoc::plant::test
