// SUNDIALS ARKODE ERKStep integration of the N-branch network (the real-time plant solver): the
// scheme of ArkodePlantStepper (classic RK4, fixed internal step, reset + stop time at every 50 us
// boundary, e(t) evaluated continuously in the RHS) over the whole state vector. The topology is
// read by the RHS, so a breaker operation or a load step costs nothing here.
//
// Stability: RK4 is explicit, so the internal step h must resolve the network's fastest mode.
// Construction checks every phase's eigenvalues, in both breaker states, against RK4's stability
// region (|R(h lambda)| <= 1) and throws std::invalid_argument naming the mode if one lies
// outside; SetLoad() refuses a load whose own time constant L/R is shorter than h/2.5 (RK4's real
// stability limit is h/2.785). With one branch and no line this is, operation for operation,
// ArkodePlantStepper.
// Construction is NOT real-time safe (throws); Step() etc.: see NetworkStepper.
#pragma once

#include "plant_hil/model/network_stepper.hpp"
#include "plant_hil/solver/erk_integrator.hpp"

namespace svoc::plant {

class NetworkArkodeStepper final : public NetworkStepper {
 public:
  NetworkArkodeStepper(const NetworkParams& p, const GridEmulator& grid, double internal_step_s = 12.5e-6);
  const char* name() const noexcept override { return "arkode"; }

  double internal_step_s() const noexcept { return erk_.h_s(); }
  int last_flag() const noexcept { return last_flag_; }

 private:
  StepStatus Advance(const NetworkDrive& d, double t0, double t1, NetworkState* x1) noexcept override;
  bool Integrable(const LoadParams& l) const noexcept override;
  static int Rhs(double t, const double* x, double* dx, void* self) noexcept;
  void CheckStability(double h_s) const;

  int last_flag_ = 0;
  NetworkDrive drive_now_{};  // read by the RHS
  ErkIntegrator erk_;         // declared last: its warm-up step calls Rhs
};

}  // namespace svoc::plant
