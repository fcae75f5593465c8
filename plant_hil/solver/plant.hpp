// Plant facade: parameters + GridEmulator + one PlantStepper (ARKODE or exact), with measurement
// sampling and energy accounting. This is what svoc-sim / svoc-plant hold.
//
// Inputs : PlantInputs per macro step (held over Ts), grid events through grid().Set(...).
// Outputs: Measure() at the present sample instant t_s = t0 + sample*Ts.
// State  : the stepper's 12-state vector (plant_types.hpp layout), plant time, energy account.
// Before the first Step() Measure() reports the Reset state (zero by default) at t0.
//
// Real-time safety: Step(), Measure(), Reset(), grid() and the accessors are noexcept and
// allocation-free; the constructor is not (throws on bad parameters or SUNDIALS failure).
#pragma once

#include <memory>

#include "plant_hil/model/grid_emulator.hpp"
#include "plant_hil/model/plant_stepper.hpp"
#include "plant_hil/model/steady_state.hpp"

namespace svoc::plant {

// Energies since the last Reset [J]. Source energies are integrated with the trapezoidal rule over
// each macro step (u held: E_inv += u_k * (i_f,k + i_f,k+1)/2 * Ts; grid and losses: trapezoid of
// the instantaneous power); error O((omega*Ts)^2) ~ 1e-5 relative at 50 Hz.
struct EnergyAccount {
  double inverter_j = 0.0;    // delivered by the inverter legs (sum u*i_f)
  double grid_j = 0.0;        // delivered by the grid sources (sum e*i_g)
  double dissipated_j = 0.0;  // in Rf, Rg, R_load
  double stored_initial_j = 0.0;
  double stored_j = 0.0;      // present stored energy (exact, from the state)
  // Balance residual: sources - (stored change + dissipated); ~0.
  double Residual() const noexcept {
    return inverter_j + grid_j - (stored_j - stored_initial_j) - dissipated_j;
  }
};

std::unique_ptr<PlantStepper> MakePlantStepper(const PlantParams& p, const PlantSolverOptions& s,
                                               const GridEmulator& grid);

class Plant {
 public:
  explicit Plant(const PlantParams& p, const PlantSolverOptions& s = {});
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  // Advances one Ts with `in` held. On error nothing changes (see StepStatus).
  StepStatus Step(const PlantInputs& in) noexcept;
  PlantMeasurements Measure() const noexcept;

  GridEmulator& grid() noexcept { return grid_; }
  const GridEmulator& grid() const noexcept { return grid_; }

  // Plant state x0 at time t0 (grid emulator untouched); clears the energy account and counter.
  void Reset(const StateVector& x0 = StateVector::Zero(), double t0_s = 0.0) noexcept;
  // Reset to the analytic sinusoidal steady state for inverter leg phasors u_v (peak, referenced
  // to t0: u_x(t) = Re(U_x exp(j*omega*(t - t0)))) against the grid emulator's present sinusoid at
  // t0 (amplitudes and angles of its Status(), frequency of phase a). Assumes no ramp in progress.
  // For a ZOH-sampled inverter voltage pass ZohFundamental(U, omega, Ts) to include the hold.
  void ResetToSteadyState(const PhasorSet& u_v, double t0_s = 0.0) noexcept;

  const EnergyAccount& energy() const noexcept { return energy_; }
  const PlantParams& params() const noexcept { return stepper_->model().params(); }
  const PlantModel& model() const noexcept { return stepper_->model(); }
  const PlantStepper& stepper() const noexcept { return *stepper_; }
  double t_s() const noexcept { return stepper_->t_s(); }

 private:
  GridEmulator grid_;  // declared before stepper_: the stepper keeps a pointer to it
  std::unique_ptr<PlantStepper> stepper_;
  EnergyAccount energy_{};
  bool last_gates_enabled_ = true;
};

}  // namespace svoc::plant
