// ARKODE ERKStep with the classic 4-stage RK4 table at a fixed internal step: the integrator
// both plant solvers use (ArkodePlantStepper, NetworkArkodeStepper). This header does not include
// SUNDIALS (only solver/*.cpp do).
//
// Evolve(t0, t1): ERKStepReset(t0, x0) (the inputs jump at every boundary; without a reset ERK
// drops order), ERKStepSetStopTime(t1) (never step past the input change and interpolate back),
// ERKStepEvolve(t1). Construction creates the SUNContext, N_Vector and integrator once and makes
// one warm-up Evolve over [0, ts] from x = 0 (ARKODE allocates its work vectors lazily on the first
// evolve), so Evolve() never allocates; the RHS must be callable when the constructor runs.
// Construction throws std::runtime_error if a SUNDIALS call fails, std::invalid_argument if h
// does not divide ts. Evolve() is noexcept and returns the SUNDIALS flag (< 0: failure; -1000:
// t1 not reached, not a SUNDIALS code).
#pragma once

namespace svoc::plant {

class ErkIntegrator {
 public:
  using Rhs = int (*)(double t, const double* x, double* dx, void* user) noexcept;
  ErkIntegrator(int n, double h_s, double ts_s, Rhs rhs, void* user, const char* owner);
  ~ErkIntegrator();
  ErkIntegrator(const ErkIntegrator&) = delete;
  ErkIntegrator& operator=(const ErkIntegrator&) = delete;

  int Evolve(double t0, double t1, const double* x0, double* x1) noexcept;
  long rhs_evals() const noexcept;  // since the last reset (inside Evolve)
  double h_s() const noexcept { return h_s_; }

 private:
  struct Impl;
  static int Callback(double t, void* y, void* ydot, void* self) noexcept;
  int n_;
  double h_s_, ts_s_;
  Rhs rhs_;
  void* user_;
  Impl* impl_;
};

}  // namespace svoc::plant
