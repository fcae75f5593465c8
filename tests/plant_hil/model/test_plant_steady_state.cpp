// Plant model vs the analytic phasor solution of the circuit (complex impedances at 50 Hz).
//
// The inverter voltage is fed as the controller would: sampled at the 50 us step instants and held
// (ZOH). The reference therefore uses the ZOH's known fundamental, U*sinc(w*Ts/2)*exp(-j*w*Ts/2)
// (0.45 deg delay, gain 1 - 4e-5). The hold's images near 20 kHz +- 50 Hz are filtered by the LCL
// (|Y| of Lf at 20 kHz = 1/251 S) and alias back onto the 50 Hz samples at <= ~0.03 % of the
// current: that is the model error budget inside the 0.2 % / 0.2 deg tolerance.
#include <gtest/gtest.h>

#include <vector>

#include "plant_hil/model/exact_stepper.hpp"
#include "tests/support/plant_test_util.hpp"

namespace svoc::plant::test {
namespace {

struct SteadyCase {
  PlantSolverKind solver;
  bool load;
};

class PlantSteadyState : public ::testing::TestWithParam<SteadyCase> {};

struct WorstError {
  double amp = 0.0, deg = 0.0;
};

void ExpectPhasorNear(std::complex<double> got, std::complex<double> want, const char* what, int ph,
                      WorstError* worst) {
  const double amp_err = std::abs(std::abs(got) / std::abs(want) - 1.0);
  const double ph_err_deg = std::abs(std::arg(got / want)) / kDeg;
  EXPECT_LT(amp_err, 2e-3) << what << " phase " << ph << " |got|=" << std::abs(got)
                           << " |want|=" << std::abs(want);
  EXPECT_LT(ph_err_deg, 0.2) << what << " phase " << ph;
  worst->amp = std::max(worst->amp, amp_err);
  worst->deg = std::max(worst->deg, ph_err_deg);
}

TEST_P(PlantSteadyState, MatchesAnalyticPhasorsWithin0p2PercentAnd0p2Deg) {
  PlantParams p;
  for (auto& l : p.load) l.enabled = GetParam().load;
  Plant plant(p, PlantSolverOptions{GetParam().solver, 12.5e-6});
  const double w = Omega(p);
  const PhasorSet u = InverterPhasors(72.0, 3.0);
  // Settle 1 s from rest: slowest mode decays as exp(-(Rf+Rg)/(Lf+Lg) t) = exp(-50 t).
  const int settle = static_cast<int>(std::lround(1.0 / p.ts_s));
  for (int k = 0; k < settle; ++k) ASSERT_EQ(plant.Step(SampledSinusoid(u, w, plant.t_s(), true)), StepStatus::kOk);

  const int n = static_cast<int>(std::lround(1.0 / (p.grid_hz * p.ts_s)));  // 400 samples = 1 period
  std::vector<std::vector<double>> sig(kStates, std::vector<double>(n));
  const double t0 = plant.t_s();
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < kStates; ++i) sig[i][k] = plant.stepper().state()(i);
    ASSERT_EQ(plant.Step(SampledSinusoid(u, w, plant.t_s())), StepStatus::kOk);
  }
  const PhasorSet e = NominalGridPhasors(p);
  WorstError worst;
  for (int ph = 0; ph < kPhases; ++ph) {
    const PhaseSteadyState ref = SolvePhaseSteadyState(p, ph, ZohFundamental(u[ph], w, p.ts_s), e[ph], w);
    ExpectPhasorNear(Fundamental(sig[StateIndex(ph, kIf)], t0, p.ts_s, w), ref.i_f, "i_f", ph, &worst);
    ExpectPhasorNear(Fundamental(sig[StateIndex(ph, kVpcc)], t0, p.ts_s, w), ref.v_pcc, "v_pcc", ph, &worst);
    ExpectPhasorNear(Fundamental(sig[StateIndex(ph, kIg)], t0, p.ts_s, w), ref.i_g, "i_g", ph, &worst);
    if (GetParam().load) {
      ExpectPhasorNear(Fundamental(sig[StateIndex(ph, kIload)], t0, p.ts_s, w), ref.i_load, "i_load", ph, &worst);
    }
  }
  RecordProperty("worst_amplitude_error", std::to_string(worst.amp));
  RecordProperty("worst_phase_error_deg", std::to_string(worst.deg));
}

INSTANTIATE_TEST_SUITE_P(
    SolversAndLoads, PlantSteadyState,
    ::testing::Values(SteadyCase{PlantSolverKind::kExact, true}, SteadyCase{PlantSolverKind::kExact, false},
                      SteadyCase{PlantSolverKind::kArkode, true}, SteadyCase{PlantSolverKind::kArkode, false}),
    [](const auto& pinfo) {
      return std::string(pinfo.param.solver == PlantSolverKind::kExact ? "Exact" : "Arkode") +
             (pinfo.param.load ? "WithLoad" : "NoLoad");
    });

// Starting in the analytic steady state (ZOH fundamental) the plant stays there: the deviation over
// one period is only the hold's ripple, well below 0.5 % of each amplitude.
TEST(PlantSteadyState, ResetToSteadyStateStaysOnTheAnalyticTrajectory) {
  PlantParams p;
  Plant plant(p, PlantSolverOptions{PlantSolverKind::kExact, 12.5e-6});
  const double w = Omega(p);
  const PhasorSet u = InverterPhasors(72.0, 3.0);
  PhasorSet u_zoh;
  for (int ph = 0; ph < kPhases; ++ph) u_zoh[ph] = ZohFundamental(u[ph], w, p.ts_s);
  plant.ResetToSteadyState(u_zoh, 0.0);
  const PhasorSet e = NominalGridPhasors(p);
  std::array<double, kStates> max_err{}, max_ref{};
  for (int k = 0; k < 400; ++k) {
    const StateVector ref = SteadyStateAt(p, u_zoh, e, w, plant.t_s());
    for (int i = 0; i < kStates; ++i) {
      max_err[i] = std::max(max_err[i], std::abs(plant.stepper().state()(i) - ref(i)));
      max_ref[i] = std::max(max_ref[i], std::abs(ref(i)));
    }
    ASSERT_EQ(plant.Step(SampledSinusoid(u, w, plant.t_s())), StepStatus::kOk);
  }
  for (int i = 0; i < kStates; ++i) EXPECT_LT(max_err[i], 5e-3 * max_ref[i]) << "state " << i;
}

// The RHS used by the integrators is the state-space model: f(x, u, e) == A x + B [u; e].
TEST(PlantModel, DerivativeEqualsStateSpaceModel) {
  PlantParams p;
  p.load[1].enabled = false;
  const PlantModel m(p);
  StateVector x;
  for (int i = 0; i < kStates; ++i) x(i) = std::sin(1.0 + i) * 10.0;
  const std::array<double, 3> u{12.0, -40.0, 80.0}, e{70.0, -20.0, 3.0};
  Eigen::Matrix<double, kInputs, 1> ue;
  ue << u[0], u[1], u[2], e[0], e[1], e[2];
  const StateVector ref = m.A() * x + m.B() * ue;
  const StateVector got = m.Derivative(x, u, e);
  EXPECT_LT((got - ref).norm(), 1e-9 * ref.norm());
  // Stored-energy rate equals source power minus losses (dW/dt = x' . grad W).
  const double eps = 1e-7;
  const double dw = (m.StoredEnergy(x + eps * got) - m.StoredEnergy(x - eps * got)) / (2 * eps);
  const double balance = m.InverterPower(x, u) + m.GridPower(x, e) - m.DissipatedPower(x);
  EXPECT_NEAR(dw, balance, 1e-6 * std::abs(balance) + 1e-9);
}

}  // namespace
}  // namespace svoc::plant::test
