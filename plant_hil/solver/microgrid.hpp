// N-branch plant facade (the microgrid beside the single-inverter Plant of plant.hpp): parameters +
// GridEmulator + one NetworkStepper (ARKODE or exact), measurement sampling, breaker and load
// operations, energy accounting. This is what an N-inverter simulator / svoc-plant holds.
//
// Inputs : NetworkInputs per macro step (one PlantInputs per branch, held over Ts); grid events
//          through grid().Set(...); OpenBreaker / CloseBreaker / SetLoad between steps.
// Outputs: Measure() (everything) or MeasureBranch(k) (what inverter k's board sends, in the
//          single-inverter PlantMeasurements format) at t_s = t0 + sample * Ts.
// State  : the stepper's network state (network_types.hpp layout), topology, plant time, energy.
// Before the first Step() the measurements report the Reset state (zero by default) at t0.
// With NetworkFromPlant(p) (one branch, no line, one load, breaker closed) MeasureBranch(0) equals
// Plant(p).Measure() bit for bit, with either solver (tests/plant_hil/model/test_network_equality.cpp).
//
// Real-time safety: everything but the constructor is noexcept and allocation-free (the exact
// solver recomputes a phase's discretisation once per topology change: ~tens of us, see
// tests/plant_hil/solver/bench_plant.cpp); the constructor throws on bad parameters or SUNDIALS failure.
#pragma once

#include <memory>

#include "plant_hil/model/grid_emulator.hpp"
#include "plant_hil/model/network_stepper.hpp"
#include "plant_hil/model/steady_state.hpp"

namespace svoc::plant {

// Energies since the last Reset [J] (trapezoidal as EnergyAccount in plant.hpp).
struct NetworkEnergy {
  double inverter_j = 0.0;    // delivered by all inverter legs (sum u * i_f)
  double grid_j = 0.0;        // delivered by the grid source (sum e * i_g)
  double dissipated_j = 0.0;  // in Rf, Rl, Rg, R_load
  double switching_j = 0.0;   // removed by switching (breaker closing, chopped currents, load steps)
  double stored_initial_j = 0.0;
  double stored_j = 0.0;
  double Residual() const noexcept {
    return inverter_j + grid_j - (stored_j - stored_initial_j) - dissipated_j - switching_j;
  }
};

std::unique_ptr<NetworkStepper> MakeNetworkStepper(const NetworkParams& p, const PlantSolverOptions& s,
                                                   const GridEmulator& grid);

class MicrogridPlant {
 public:
  explicit MicrogridPlant(const NetworkParams& p, const PlantSolverOptions& s = {});
  MicrogridPlant(const MicrogridPlant&) = delete;
  MicrogridPlant& operator=(const MicrogridPlant&) = delete;

  StepStatus Step(const NetworkInputs& in) noexcept;
  NetworkMeasurements Measure() const noexcept;
  // Every pole closed (Measure().breaker_closed, without computing the rest of the measurement).
  bool BreakerClosed() const noexcept;
  // k in 0..n_branches-1; another k gives only sample and t_s (everything else 0, v_dc_v = 0).
  PlantMeasurements MeasureBranch(int k) const noexcept;

  GridEmulator& grid() noexcept { return grid_; }
  const GridEmulator& grid() const noexcept { return grid_; }

  // Breaker and load operations (NetworkStepper): take effect now, between two steps.
  bool OpenBreaker() noexcept { return OpenBreaker(params().breaker_interrupt); }
  bool OpenBreaker(Interrupt how) noexcept;
  bool CloseBreaker() noexcept;
  bool SetLoad(int j, int phase, const LoadParams& l, Interrupt how = Interrupt::kAtCurrentZero) noexcept;
  // All three phases of load j; false (nothing changed) if any phase's value is refused.
  bool SetLoad(int j, const BusLoadParams& l, Interrupt how = Interrupt::kAtCurrentZero) noexcept;

  // State x0 (size layout().states(); else false, nothing changes) at t0, or zero; clears the
  // energy account and the counter. Grid emulator and topology untouched.
  bool Reset(const NetworkState& x0, double t0_s = 0.0) noexcept;
  void Reset(double t0_s = 0.0) noexcept;
  void RestoreInitialTopology() noexcept;  // breaker and loads as in the parameters
  // Analytic sinusoidal steady state (SolveNetworkPhaseSteadyState) for leg phasors u_v[k] (peak,
  // referenced to t0) against the grid emulator's present sinusoid at t0, present topology.
  void ResetToSteadyState(const std::array<PhasorSet, kMaxBranches>& u_v, double t0_s = 0.0) noexcept;

  const NetworkEnergy& energy() const noexcept { return energy_; }
  const NetworkParams& params() const noexcept { return stepper_->model().params(); }
  const NetworkModel& model() const noexcept { return stepper_->model(); }
  const NetworkLayout& layout() const noexcept { return stepper_->layout(); }
  const NetworkStepper& stepper() const noexcept { return *stepper_; }
  NetworkStepper& stepper() noexcept { return *stepper_; }
  double t_s() const noexcept { return stepper_->t_s(); }

 private:
  void Rebook() noexcept;  // stored and switching energy after an operation

  GridEmulator grid_;  // declared before stepper_: the stepper keeps a pointer to it
  std::unique_ptr<NetworkStepper> stepper_;
  NetworkEnergy energy_{};
  std::array<bool, kMaxBranches> last_gates_enabled_{};
};

}  // namespace svoc::plant
