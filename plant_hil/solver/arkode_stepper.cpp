#include "plant_hil/solver/arkode_stepper.hpp"

namespace svoc::plant {

int ArkodePlantStepper::Rhs(double t, const double* x, double* dx, void* self_v) noexcept {
  auto* self = static_cast<ArkodePlantStepper*>(self_v);
  const LegDrive& d = self->drive_now_;
  for (int ph = 0; ph < kPhases; ++ph) {
    const int o = kStatesPerPhase * ph;
    self->model_.PhaseDerivative(ph, x + o, d.u_v[ph], self->grid_->Voltage(ph, t),
                                 d.mode[ph] == LegMode::kBlocked, dx + o);
  }
  return 0;
}

ArkodePlantStepper::ArkodePlantStepper(const PlantParams& p, const GridEmulator& grid,
                                       double internal_step_s)
    : PlantStepper(p, grid),
      erk_(kStates, internal_step_s, p.ts_s, &ArkodePlantStepper::Rhs, this, "ArkodePlantStepper") {}

StepStatus ArkodePlantStepper::Step(const PlantInputs& in) noexcept {
  if (!Finite(in)) return StepStatus::kBadInput;
  const double t0 = TimeOf(sample_), t1 = TimeOf(sample_ + 1);
  drive_now_ = ResolveLegDrive(model_.params(), in, x_);
  StateVector x1;
  last_flag_ = erk_.Evolve(t0, t1, x_.data(), x1.data());
  if (last_flag_ < 0) return StepStatus::kSolverError;
  ApplyDiodeCommutation(drive_now_, &x1);
  if (!x1.allFinite()) return StepStatus::kNonFinite;
  x_ = x1;
  drive_ = drive_now_;
  ++sample_;
  return StepStatus::kOk;
}

}  // namespace svoc::plant
