#include "plant_hil/model/exact_stepper.hpp"

#include <cmath>

#include <unsupported/Eigen/MatrixFunctions>

namespace svoc::plant {

bool PlantStepper::Finite(const PlantInputs& in) noexcept {
  for (double u : in.u_inv_v) {
    if (!std::isfinite(u)) return false;
  }
  return true;
}

ExactPlantStepper::ExactPlantStepper(const PlantParams& p, const GridEmulator& grid)
    : PlantStepper(p, grid) {
  constexpr int n = kStatesPerPhase;
  using Aug = Eigen::Matrix<double, n + 3, n + 3>;
  const double ts = p.ts_s;
  for (int ph = 0; ph < kPhases; ++ph) {
    for (int blocked = 0; blocked < 2; ++blocked) {
      Aug m = Aug::Zero();
      m.block<n, n>(0, 0) = model_.PhaseA(ph, blocked != 0);
      m.block<n, 1>(0, n) = model_.PhaseBu(ph, blocked != 0);
      m.block<n, 1>(0, n + 1) = model_.PhaseBe(ph);
      m(n + 1, n + 2) = 1.0 / ts;  // e(t) = e_k + (t/Ts) * (e_k+1 - e_k)
      const Aug e = (m * ts).exp();
      PhaseDiscrete& d = d_[ph][blocked];
      d.ad = e.block<n, n>(0, 0);
      d.bd0 = e.block<n, 1>(0, n);
      d.g0 = e.block<n, 1>(0, n + 1);
      d.g1 = e.block<n, 1>(0, n + 2);
    }
  }
}

StepStatus ExactPlantStepper::Step(const PlantInputs& in) noexcept {
  if (!Finite(in)) return StepStatus::kBadInput;
  const double t0 = TimeOf(sample_), t1 = TimeOf(sample_ + 1);
  const LegDrive drive = ResolveLegDrive(model_.params(), in, x_);
  StateVector x1;
  for (int ph = 0; ph < kPhases; ++ph) {
    const bool blocked = drive.mode[ph] == LegMode::kBlocked;
    const PhaseDiscrete& d = d_[ph][blocked ? 1 : 0];
    const double e0 = grid_->Voltage(ph, t0), e1 = grid_->Voltage(ph, t1);
    const double u = blocked ? 0.0 : drive.u_v[ph];
    const int o = kStatesPerPhase * ph;
    x1.segment<kStatesPerPhase>(o) =
        d.ad * x_.segment<kStatesPerPhase>(o) + d.bd0 * u + d.g0 * e0 + d.g1 * (e1 - e0);
  }
  ApplyDiodeCommutation(drive, &x1);
  if (!x1.allFinite()) return StepStatus::kNonFinite;
  x_ = x1;
  drive_ = drive;
  ++sample_;
  return StepStatus::kOk;
}

}  // namespace svoc::plant
