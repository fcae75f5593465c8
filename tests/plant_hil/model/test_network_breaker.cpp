// Grid breaker and load steps of the N-branch plant: an open breaker carries exactly no current and
// the island does not see the grid; the poles open at their current zeros (or at once, forced);
// closing shares the charge of the two capacitances; loads connect from zero current and
// disconnect at their current zero; refused operations change nothing.
#include <gtest/gtest.h>

#include "tests/support/network_test_util.hpp"

namespace svoc::plant::test {
namespace {

constexpr double kW = 2.0 * kPi * 50.0;

class NetworkBreaker : public ::testing::TestWithParam<PlantSolverKind> {};

// Two identical islands, one grid emulator left nominal, the other sagged, frequency-stepped and
// phase-jumped: the islands' states (every slot but the grid side) are identical number for
// number, the breaker current is exactly 0, and only the voltage across the breaker differs.
TEST_P(NetworkBreaker, OpenBreakerCarriesExactlyNoCurrentAndTheIslandIgnoresTheGrid) {
  const NetworkParams p = TestMicrogrid(2, true);
  MicrogridPlant a(p, PlantSolverOptions{GetParam(), 12.5e-6});
  MicrogridPlant b(p, PlantSolverOptions{GetParam(), 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  const NetworkLayout& lay = a.layout();
  double max_dv_breaker = 0.0;
  for (long k = 0; k < 12000; ++k) {
    if (k == 4000) {
      ASSERT_TRUE(a.OpenBreaker(Interrupt::kForced));
      ASSERT_TRUE(b.OpenBreaker(Interrupt::kForced));
      b.grid().Set(0, GridTarget{.amplitude_pu = 0.1}, b.t_s());
    }
    if (k == 6000) b.grid().SetAll(GridTarget{.frequency_hz = 52.0}, b.t_s());
    if (k == 8000) b.grid().Set(1, GridTarget{.phase_jump_deg = 90.0}, b.t_s());
    ASSERT_EQ(a.Step(SampledBranches(u, 2, kW, a.t_s())), StepStatus::kOk);
    ASSERT_EQ(b.Step(SampledBranches(u, 2, kW, b.t_s())), StepStatus::kOk);
    if (k < 4000) continue;
    const NetworkMeasurements ma = a.Measure(), mb = b.Measure();
    for (int ph = 0; ph < kPhases; ++ph) {
      ASSERT_EQ(ma.breaker[ph], PoleState::kOpen);
      ASSERT_EQ(mb.i_breaker_a[ph], 0.0) << "k=" << k;
      for (int s = 0; s < lay.slots; ++s) {
        if (s == lay.i_g || s == lay.v_g) continue;
        ASSERT_EQ(a.stepper().state()(lay.Index(ph, s)), b.stepper().state()(lay.Index(ph, s)))
            << "k=" << k << " phase " << ph << " slot " << s;
      }
      EXPECT_EQ(ma.v_breaker_v[ph], ma.v_grid_side_v[ph] - ma.v_bus_v[ph]);
      max_dv_breaker = std::max(max_dv_breaker, std::abs(mb.v_breaker_v[ph] - ma.v_breaker_v[ph]));
    }
  }
  EXPECT_GT(max_dv_breaker, 50.0);  // the sync check sees the disturbed grid
}

// Exporting through the closed breaker, an open command at the current zero: each pole keeps
// conducting until its own current reaches zero, so the poles open at different instants, all
// within half a cycle (+ one step), and the current interrupted is the zero crossing's residue,
// at most |di/dt| * Ts <= w * I_peak * Ts. After that: exactly zero.
TEST_P(NetworkBreaker, PolesOpenAtTheirOwnCurrentZerosWithinHalfACycle) {
  MicrogridPlant plant(TestMicrogrid(2, true), PlantSolverOptions{GetParam(), 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive(8.0);
  const long settle = 10000, cmd = settle;
  std::array<double, kPhases> i_peak{};
  std::array<long, kPhases> opened_at{-1, -1, -1};
  for (long k = 0; k < settle + 400; ++k) {
    if (k == cmd) {
      ASSERT_TRUE(plant.OpenBreaker(Interrupt::kAtCurrentZero));
    }
    const NetworkMeasurements before = plant.Measure();
    ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
    const NetworkMeasurements m = plant.Measure();
    for (int ph = 0; ph < kPhases; ++ph) {
      if (k >= settle - 400 && k < settle) i_peak[ph] = std::max(i_peak[ph], std::abs(m.i_breaker_a[ph]));
      if (k >= cmd && opened_at[ph] < 0) {
        if (m.breaker[ph] == PoleState::kOpen) {
          opened_at[ph] = k;
          // The current at the end of the opening step, as if the pole had stayed closed.
          NetworkModel closed = plant.model();
          closed.set_breaker(ph, PoleState::kClosed);
          const double residue = closed.BreakerCurrent(ph, plant.stepper().state().data() + plant.layout().Index(ph, 0));
          EXPECT_LE(before.i_breaker_a[ph] * residue, 0.0) << "phase " << ph << ": no zero crossed";
          EXPECT_LE(std::abs(residue), kW * i_peak[ph] * 50e-6) << "phase " << ph;
        } else {
          EXPECT_EQ(m.breaker[ph], PoleState::kOpening);
          EXPECT_NE(m.i_breaker_a[ph], 0.0);
        }
      }
      if (opened_at[ph] >= 0) {
        EXPECT_EQ(m.i_breaker_a[ph], 0.0);
      }
    }
  }
  for (int ph = 0; ph < kPhases; ++ph) {
    EXPECT_GT(i_peak[ph], 2.0) << "phase " << ph << ": the breaker must carry a real current";
    ASSERT_GE(opened_at[ph], cmd) << "phase " << ph << " never opened";
    EXPECT_LE(opened_at[ph] - cmd, 200 + 1) << "phase " << ph;  // half a cycle = 200 steps
  }
  EXPECT_FALSE(opened_at[0] == opened_at[1] && opened_at[1] == opened_at[2]);
  EXPECT_FALSE(plant.Measure().breaker_closed);
}

// Forced: every pole opens at the call; the grid inductor keeps its current (it now charges Cg) and
// the voltages are continuous.
TEST_P(NetworkBreaker, ForcedOpeningOpensEveryPoleAtOnceAndKeepsTheStateContinuous) {
  MicrogridPlant plant(TestMicrogrid(2, true), PlantSolverOptions{GetParam(), 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive(8.0);
  for (long k = 0; k < 10037; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
  const NetworkState x = plant.stepper().state();
  const NetworkMeasurements m0 = plant.Measure();
  ASSERT_TRUE(plant.OpenBreaker(Interrupt::kForced));
  EXPECT_FALSE(plant.OpenBreaker(Interrupt::kForced));  // nothing left to open
  const NetworkMeasurements m1 = plant.Measure();
  for (int ph = 0; ph < kPhases; ++ph) {
    EXPECT_NE(m0.i_breaker_a[ph], 0.0);
    EXPECT_EQ(m1.breaker[ph], PoleState::kOpen);
    EXPECT_EQ(m1.i_breaker_a[ph], 0.0);
    EXPECT_EQ(m1.i_grid_a[ph], m0.i_grid_a[ph]);
    EXPECT_EQ(m1.v_grid_side_v[ph], m0.v_bus_v[ph]);
    EXPECT_EQ(m1.v_breaker_v[ph], 0.0);
  }
  for (int i = 0; i < x.size(); ++i) EXPECT_EQ(plant.stepper().state()(i), x(i)) << i;
  EXPECT_EQ(plant.energy().switching_j, 0.0);  // nothing chopped: Cg takes the current
}

// Closing with the island out of phase: the two capacitances share their charge (v after =
// (C_open v_bus + Cg v_g) / (C_open + Cg)), the inductor currents are continuous and the energy
// 1/2 C_open Cg / (C_open + Cg) dv^2 is booked.
TEST_P(NetworkBreaker, ClosingSharesTheChargeOfBusAndGridSideAndBooksTheLoss) {
  MicrogridPlant plant(TestMicrogrid(2, false), PlantSolverOptions{GetParam(), 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  plant.grid().SetAll(GridTarget{.phase_jump_deg = 50.0}, 0.0);
  for (long k = 0; k < 4013; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
  const NetworkMeasurements m0 = plant.Measure();
  const NetworkState x0 = plant.stepper().state();
  const double c1 = plant.model().c_bus_open_f(), c2 = plant.params().grid.cg_f;
  const double w0 = plant.model().StoredEnergy(x0), sw0 = plant.energy().switching_j;
  ASSERT_TRUE(plant.CloseBreaker());
  EXPECT_FALSE(plant.CloseBreaker());
  const NetworkMeasurements m1 = plant.Measure();
  const NetworkLayout& lay = plant.layout();
  double loss = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double dv = m0.v_bus_v[ph] - m0.v_grid_side_v[ph];
    EXPECT_GT(std::abs(dv), 5.0) << "phase " << ph << ": the closing must be out of phase";
    loss += 0.5 * c1 * c2 / (c1 + c2) * dv * dv;
    EXPECT_NEAR(m1.v_bus_v[ph], (c1 * m0.v_bus_v[ph] + c2 * m0.v_grid_side_v[ph]) / (c1 + c2), 1e-12 * 100.0);
    EXPECT_EQ(m1.v_grid_side_v[ph], m1.v_bus_v[ph]);
    EXPECT_TRUE(m1.breaker_closed);
    for (int k = 0; k < 2; ++k) EXPECT_EQ(m1.branch[k].i_inv_a[ph], m0.branch[k].i_inv_a[ph]);
    EXPECT_EQ(m1.i_grid_a[ph], m0.i_grid_a[ph]);
    EXPECT_EQ(plant.stepper().state()(lay.Index(ph, lay.i_line[1])), x0(lay.Index(ph, lay.i_line[1])));
  }
  EXPECT_NEAR(plant.energy().switching_j - sw0, loss, 1e-12 * loss);
  EXPECT_NEAR(w0 - plant.model().StoredEnergy(plant.stepper().state()), loss, 1e-9 * w0);
  for (long k = 0; k < 2000; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
  for (int ph = 0; ph < kPhases; ++ph) EXPECT_NE(plant.Measure().i_breaker_a[ph], 0.0);
}

// Without a grid-side capacitor there is no node to take the Lg current: a pole opens at its
// current zero with i_g set to exactly 0, and the grid side then reads the source voltage.
TEST_P(NetworkBreaker, WithoutCgThePoleOpensAtTheZeroAndTheGridSideReadsTheSource) {
  NetworkParams p = TestMicrogrid(1, true);
  p.grid.cg_f = 0.0;
  MicrogridPlant plant(p, PlantSolverOptions{GetParam(), 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive(8.0);
  for (long k = 0; k < 10000; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 1, kW, plant.t_s())), StepStatus::kOk);
  ASSERT_TRUE(plant.OpenBreaker(Interrupt::kAtCurrentZero));
  for (long k = 0; k < 1000; ++k) {
    ASSERT_EQ(plant.Step(SampledBranches(u, 1, kW, plant.t_s())), StepStatus::kOk);
    if (k < 201) continue;
    const NetworkMeasurements m = plant.Measure();
    for (int ph = 0; ph < kPhases; ++ph) {
      ASSERT_EQ(m.breaker[ph], PoleState::kOpen);
      ASSERT_EQ(m.i_grid_a[ph], 0.0);
      ASSERT_EQ(m.i_breaker_a[ph], 0.0);
      ASSERT_EQ(m.v_grid_side_v[ph], m.e_grid_v[ph]);
    }
  }
  // The chopped residue (1/2 Lg i^2 of at most w*I*Ts) is booked and tiny.
  EXPECT_GT(plant.energy().switching_j, 0.0);
  EXPECT_LT(plant.energy().switching_j, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Solvers, NetworkBreaker,
                         ::testing::Values(PlantSolverKind::kExact, PlantSolverKind::kArkode),
                         [](const auto& pinfo) {
                           return std::string(pinfo.param == PlantSolverKind::kExact ? "Exact" : "Arkode");
                         });

// A load step settles to the analytic steady state of the new load (here 35 -> 12 ohm on phase b
// of load 1, grid-connected), like the configured load does.
TEST(NetworkLoads, LoadStepSettlesToTheNewLoadsAnalyticPhasor) {
  MicrogridPlant plant(TestMicrogrid(2, true), PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  for (long k = 0; k < 2000; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
  ASSERT_TRUE(plant.SetLoad(0, 1, LoadParams{true, 12.0, 6e-3}));
  for (long k = 0; k < 20000; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
  std::vector<double> il(400);
  const double t0 = plant.t_s();
  for (int k = 0; k < 400; ++k) {
    il[k] = plant.Measure().i_load_a[0][1];
    ASSERT_EQ(plant.Step(SampledBranches(u, 2, kW, plant.t_s())), StepStatus::kOk);
  }
  BranchPhasors uz{ZohFundamental(u[0][1], kW, 50e-6), ZohFundamental(u[1][1], kW, 50e-6)};
  const SlotPhasors ref = SolveNetworkPhaseSteadyState(plant.model(), 1, uz, NominalGridPhasors(PlantParams{})[1], kW);
  const std::complex<double> got = Fundamental(il, t0, 50e-6, kW), want = ref[plant.layout().i_load[0]];
  EXPECT_LT(std::abs(std::abs(got) / std::abs(want) - 1.0), 2e-3);
  EXPECT_LT(std::abs(std::arg(got / want)) / kDeg, 0.2);
  EXPECT_GT(std::abs(want), 5.0);  // 12 ohm + 6 mH at ~70 V: ~5.7 A peak, the new value
}

// Connect: the load current starts from exactly 0. Disconnect: the contactor conducts until the
// current's zero (within half a cycle), then the current is 0 and stays 0.
TEST(NetworkLoads, LoadConnectsFromZeroCurrentAndDisconnectsAtItsCurrentZero) {
  MicrogridPlant plant(TestMicrogrid(1, false), PlantSolverOptions{PlantSolverKind::kArkode, 12.5e-6});
  const std::array<PhasorSet, kMaxBranches> u = BranchDrive();
  for (long k = 0; k < 1000; ++k) ASSERT_EQ(plant.Step(SampledBranches(u, 1, kW, plant.t_s())), StepStatus::kOk);
  EXPECT_EQ(plant.Measure().i_load_a[1][0], 0.0);
  ASSERT_TRUE(plant.SetLoad(1, 0, LoadParams{true, 15.0, 3e-3}));
  EXPECT_EQ(plant.Measure().i_load_a[1][0], 0.0);
  double i_peak = 0.0;
  for (long k = 0; k < 2017; ++k) {
    ASSERT_EQ(plant.Step(SampledBranches(u, 1, kW, plant.t_s())), StepStatus::kOk);
    if (k >= 1600) i_peak = std::max(i_peak, std::abs(plant.Measure().i_load_a[1][0]));
  }
  EXPECT_GT(std::abs(plant.Measure().i_load_a[1][0]), 0.5);
  const double sw0 = plant.energy().switching_j;
  ASSERT_TRUE(plant.SetLoad(1, 0, LoadParams{false, 15.0, 3e-3}));
  EXPECT_TRUE(plant.model().load(1, 0).enabled);  // still conducting
  long opened = -1;
  for (long k = 0; k < 1000; ++k) {
    ASSERT_EQ(plant.Step(SampledBranches(u, 1, kW, plant.t_s())), StepStatus::kOk);
    if (opened < 0 && !plant.model().load(1, 0).enabled) opened = k;
    if (opened >= 0) {
      ASSERT_EQ(plant.Measure().i_load_a[1][0], 0.0);
    }
  }
  ASSERT_GE(opened, 0);
  EXPECT_LE(opened, 201);
  // Interrupted at the zero: only the crossing's residue (<= w * I_peak * Ts) was set to 0, not a
  // current of the order of I_peak.
  const double residue = kW * i_peak * 50e-6;
  EXPECT_LE(plant.energy().switching_j - sw0, 0.5 * 3e-3 * residue * residue);
  EXPECT_LT(std::abs(plant.energy().Residual()), 1e-3 * plant.energy().inverter_j);
}

TEST(NetworkLoads, RefusedLoadValuesChangeNothing) {
  MicrogridPlant plant(TestMicrogrid(2, true), PlantSolverOptions{PlantSolverKind::kArkode, 12.5e-6});
  const LoadParams before = plant.model().load(0, 0);
  EXPECT_FALSE(plant.SetLoad(2, 0, LoadParams{true, 10.0, 5e-3}));             // no load 3
  EXPECT_FALSE(plant.SetLoad(0, 3, LoadParams{true, 10.0, 5e-3}));             // no phase 3
  EXPECT_FALSE(plant.SetLoad(0, 0, LoadParams{true, std::nan(""), 5e-3}));
  EXPECT_FALSE(plant.SetLoad(0, 0, LoadParams{true, -1.0, 5e-3}));
  EXPECT_FALSE(plant.SetLoad(0, 0, LoadParams{true, 10.0, 0.0}));              // needs an L
  EXPECT_FALSE(plant.SetLoad(0, 0, LoadParams{true, 1000.0, 1e-3}));           // L/R = 1 us < h/2.5
  BusLoadParams three;
  three.phase = {LoadParams{true, 10.0, 5e-3}, LoadParams{true, 10.0, 5e-3}, LoadParams{true, -3.0, 5e-3}};
  EXPECT_FALSE(plant.SetLoad(0, three));                                        // one bad phase
  for (int ph = 0; ph < kPhases; ++ph) {
    EXPECT_EQ(plant.model().load(0, ph).r_ohm, TestMicrogrid(2, true).load[0].phase[ph].r_ohm);
  }
  EXPECT_EQ(plant.model().load(0, 0).l_h, before.l_h);
  EXPECT_EQ(plant.stepper().topology_changes(), 0u);
  // The exact solver has no stability limit: the fast load is accepted there.
  MicrogridPlant ex(TestMicrogrid(2, true), PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  EXPECT_TRUE(ex.SetLoad(0, 0, LoadParams{true, 1000.0, 1e-3}));
}

TEST(NetworkMeasure, ABranchThatDoesNotExistMeasuresNothing) {
  MicrogridPlant plant(TestMicrogrid(2, true), PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  ASSERT_EQ(plant.Step(SampledBranches(BranchDrive(), 2, kW, 0.0)), StepStatus::kOk);
  for (int k : {-1, 2, 4}) {
    const PlantMeasurements m = plant.MeasureBranch(k);
    EXPECT_EQ(m.sample, 1u);
    EXPECT_EQ(m.v_dc_v, 0.0);
    EXPECT_EQ(m.i_inv_a[0], 0.0);
  }
  EXPECT_EQ(plant.MeasureBranch(1).v_dc_v, 200.0);
  EXPECT_EQ(plant.Measure().branch[2].v_dc_v, 0.0);
}

TEST(NetworkParamsCheck, NonPhysicalNetworksAreRejectedNamingTheField) {
  auto error_of = [](NetworkParams p) -> std::string {
    try {
      NetworkModel m(p);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  NetworkParams p = TestMicrogrid(2, true);
  p.n_branches = 5;
  EXPECT_NE(error_of(p).find("n_branches"), std::string::npos);
  p = TestMicrogrid(2, true);
  p.branch[1].line_l_h = 0.0;  // R without L
  EXPECT_NE(error_of(p).find("branch[1].line_l_h"), std::string::npos);
  p = TestMicrogrid(2, true);
  p.branch[0].line_r_ohm = 0.1;
  p.branch[0].line_l_h = 1e-3;  // now both behind lines and no bus capacitance
  EXPECT_NE(error_of(p).find("bus needs a capacitance"), std::string::npos);
  p.bus_c_f = 2e-6;
  EXPECT_EQ(error_of(p), "");
  p = TestMicrogrid(2, true);
  p.load[0].phase[2].l_h = 0.0;
  EXPECT_NE(error_of(p).find("load[0] phase 2"), std::string::npos);
  p = TestMicrogrid(2, true);
  p.grid.lg_h = std::nan("");
  EXPECT_NE(error_of(p).find("grid.lg_h"), std::string::npos);
}

// RK4 is explicit: a network mode the internal step cannot resolve is refused at construction,
// with the mode named (here a 30 uH line into 1 uF: ~29 kHz against h = 25 us).
TEST(NetworkParamsCheck, ArkodeRefusesANetworkModeItsStepCannotResolve) {
  NetworkParams p = TestMicrogrid(2, true);
  p.branch[1].line_l_h = 30e-6;
  p.branch[1].cf_f = 1e-6;
  try {
    MicrogridPlant plant(p, PlantSolverOptions{PlantSolverKind::kArkode, 25e-6});
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("too long"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(MicrogridPlant(p, PlantSolverOptions{PlantSolverKind::kArkode, 2.5e-6}));
  EXPECT_NO_THROW(MicrogridPlant(p, PlantSolverOptions{PlantSolverKind::kExact, 25e-6}));
}

}  // namespace
}  // namespace svoc::plant::test
