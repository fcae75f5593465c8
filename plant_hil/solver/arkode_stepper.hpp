// SUNDIALS ARKODE ERKStep integration of the plant (the real-time plant solver).
//
// Per macro step [t_k, t_k+1] (see PlantStepper for the common contract):
//   ERKStepReset(t_k, x_k)      the inputs jump at every boundary; without a reset ERK drops order
//   ERKStepSetStopTime(t_k+1)   never step past the input change and interpolate back
//   ERKStepEvolve(t_k+1)        fixed internal step h (default Ts/4 = 12.5 us), classic 4-stage RK4
// The leg voltage u is held over the step; the grid source e(t) is evaluated continuously inside
// the RHS from the GridEmulator. A blocked leg (gates off, diodes not conducting) has di_f/dt = 0.
//
// Construction (creates the SUNContext, N_Vector and integrator once) is NOT real-time safe and
// throws std::runtime_error if any SUNDIALS call fails, std::invalid_argument on bad parameters.
// Step() is noexcept, does not allocate, checks every SUNDIALS return code and reports a failure as
// StepStatus::kSolverError (state and time unchanged; last_flag() holds the SUNDIALS code).
#pragma once

#include "plant_hil/model/plant_stepper.hpp"
#include "plant_hil/solver/erk_integrator.hpp"

namespace svoc::plant {

class ArkodePlantStepper final : public PlantStepper {
 public:
  ArkodePlantStepper(const PlantParams& p, const GridEmulator& grid, double internal_step_s = 12.5e-6);
  ~ArkodePlantStepper() override = default;

  StepStatus Step(const PlantInputs& in) noexcept override;
  const char* name() const noexcept override { return "arkode"; }

  double internal_step_s() const noexcept { return erk_.h_s(); }
  int last_flag() const noexcept { return last_flag_; }  // last SUNDIALS return code
  long rhs_evals() const noexcept { return erk_.rhs_evals(); }  // since the last reset in Step()

 private:
  static int Rhs(double t, const double* x, double* dx, void* self) noexcept;
  int last_flag_ = 0;
  LegDrive drive_now_{};  // leg drive of the step being integrated (read by the RHS)
  ErkIntegrator erk_;     // declared last: its warm-up step calls Rhs
};

}  // namespace svoc::plant
