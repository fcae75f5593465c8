// Common part of the N-branch plant integrators (NetworkExactStepper in model/,
// NetworkArkodeStepper in solver/): state, time, topology changes (breaker, load steps) and the
// switching rules. Reads e(t) from a GridEmulator it does not own (which must outlive it).
//
// Step(): one macro step Ts with the inputs held (ZOH):
//   1. leg drive of every branch (ResolveNetworkDrive: clamp, diode modes),
//   2. integrate over [t_k, t_k+1] in the present topology (Advance, per solver),
//   3. diode commutation of every leg (CommutateLeg),
//   4. interruptions at a current zero: a pole (load contactor) commanded open opens at the end of
//      the first step over which its current reached or crossed zero (sign of the current at the
//      step start times that at the end <= 0). The crossing is detected at the step end, like the
//      diode commutation: the current interrupted is at most |di/dt| * Ts (at 50 Hz ~ 1.6 % of its
//      peak). A breaker pole needs no correction: the state is continuous through the opening
//      because Lg keeps its current, which then charges Cg on the emulator side (Cg = 0: i_g is
//      set to 0). A load contactor's remaining current is set to 0. The energy removed by these
//      corrections is booked in switching_loss_j().
// On any status other than kOk the state, time, counter and topology are unchanged.
//
// Breaker opening (why at the current zero by default): an AC breaker's arc goes out at the natural
// current zero of each pole, so the poles open up to half a cycle apart and no inductor current is
// chopped. Interrupt::kForced opens every pole at once (the Lg current commutates into Cg; with
// Cg = 0 it is chopped and ½ Lg i_g² is booked as loss); it is the choice for a test that needs
// the island to start at a given instant.
// Breaker closing: every pole at once, at the call (between steps). G and the bus become one node:
// the two capacitances share their charge, v = (C_bus,open v_bus + Cg v_g) / (C_bus,open + Cg) (an
// ideal breaker with no impedance: the equalising current is an impulse, the energy
// ½ C_bus,open Cg / (C_bus,open + Cg) (v_bus - v_g)² is booked as loss). The inductor currents
// (every i_f, i_line, i_g) are continuous, so the inverters see the out-of-sync closing as a step in
// their capacitor voltage, as they would on the bench.
// Load steps: SetLoad() changes R, L at once (inductor current continuous, the change of ½ L i² is
// booked), connects at once (the current starts from 0) and disconnects at the current zero (or
// forced, as the breaker).
//
// Real-time safety: Step(), Reset(), OpenBreaker(), CloseBreaker(), SetLoad() are noexcept and do
// not allocate (the exact stepper recomputes its discretisation inside them, once per change).
#pragma once

#include <cstdint>

#include "plant_hil/model/grid_emulator.hpp"
#include "plant_hil/model/network_model.hpp"

namespace svoc::plant {

class NetworkStepper {
 public:
  virtual ~NetworkStepper() = default;
  NetworkStepper(const NetworkStepper&) = delete;
  NetworkStepper& operator=(const NetworkStepper&) = delete;

  StepStatus Step(const NetworkInputs& in) noexcept;
  // x(t0) = x0 (its size must be layout().states(), else false and nothing changes), sample 0,
  // switching loss 0. The topology stays as it is (RestoreInitialTopology() resets it).
  bool Reset(const NetworkState& x0, double t0_s = 0.0) noexcept;
  void RestoreInitialTopology() noexcept;

  // Returns false if every pole is already open (or opening, for kAtCurrentZero).
  bool OpenBreaker(Interrupt how) noexcept;
  // Returns false if every pole already conducts. An opening in progress is cancelled.
  bool CloseBreaker() noexcept;
  // Load j (0..n_loads-1), phase 0..2. False (nothing changes) for a bad index or value, or a value
  // the solver cannot integrate stably (ARKODE: see NetworkArkodeStepper).
  bool SetLoad(int j, int phase, const LoadParams& l, Interrupt how = Interrupt::kAtCurrentZero) noexcept;
  // Would SetLoad accept this (index, value, solver)? Changes nothing.
  bool AcceptsLoad(int j, int phase, const LoadParams& l) const noexcept;

  virtual const char* name() const noexcept = 0;

  const NetworkState& state() const noexcept { return x_; }
  double t_s() const noexcept { return t0_s_ + static_cast<double>(sample_) * model_.params().ts_s; }
  std::uint64_t sample() const noexcept { return sample_; }
  const NetworkDrive& last_drive() const noexcept { return drive_; }
  const NetworkModel& model() const noexcept { return model_; }
  const NetworkLayout& layout() const noexcept { return model_.layout(); }
  const GridEmulator& grid() const noexcept { return *grid_; }
  double switching_loss_j() const noexcept { return switching_loss_j_; }
  // Topology changes of each phase since construction (breaker poles, load contactors, values).
  std::uint64_t topology_changes() const noexcept { return topology_changes_; }

 protected:
  NetworkStepper(const NetworkParams& p, const GridEmulator& grid);
  double TimeOf(std::uint64_t k) const noexcept {
    return t0_s_ + static_cast<double>(k) * model_.params().ts_s;
  }
  // Integrates x_ over [t0, t1] with the drive held; writes x1 (sized like x_).
  virtual StepStatus Advance(const NetworkDrive& d, double t0, double t1, NetworkState* x1) noexcept = 0;
  // The topology of `phase` changed (called after the model was updated).
  virtual void OnTopologyChanged(int phase) noexcept { (void)phase; }
  virtual bool Integrable(const LoadParams& l) const noexcept { (void)l; return true; }

  double* Block(NetworkState* x, int phase) const noexcept {
    return x->data() + model_.layout().Index(phase, 0);
  }
  const double* Block(const NetworkState& x, int phase) const noexcept {
    return x.data() + model_.layout().Index(phase, 0);
  }

  NetworkModel model_;
  const GridEmulator* grid_;
  NetworkState x_;
  double t0_s_ = 0.0;
  std::uint64_t sample_ = 0;
  NetworkDrive drive_{};

 private:
  bool Finite(const NetworkInputs& in) const noexcept;
  void OpenPole(int phase, double* x) noexcept;   // split G from the bus
  void ClosePole(int phase, double* x) noexcept;  // merge G into the bus
  // Step 4 of Step(): interruptions due at the end of the step x0 -> x1. Bit p of the result:
  // phase p's topology changed.
  unsigned FinishInterruptions(const NetworkState& x0, NetworkState* x1) noexcept;
  void HoldInactiveSlots(double t1, NetworkState* x1) const noexcept;
  void Changed(int phase) noexcept;

  double switching_loss_j_ = 0.0;
  std::uint64_t topology_changes_ = 0;
};

}  // namespace svoc::plant
