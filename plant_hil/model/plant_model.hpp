// Virtual plant: the continuous-time equations (pure math, no integrator). See plant_types.hpp for
// the circuit, the sign conventions and the state layout.
//
// Everything here is real-time safe (no allocation, no exceptions) except the constructor and
// CheckPlantParams, which may throw std::invalid_argument.
#pragma once

#include <string>

#include "plant_hil/model/plant_types.hpp"

namespace svoc::plant {

// Throws std::invalid_argument naming the offending field if a parameter is not finite or not
// physical (L, C > 0, R >= 0, vdc_half > 0, Ts > 0, grid nominal > 0). NOT real-time safe.
void CheckPlantParams(const PlantParams& p);

// One leg of one phase (the rule below), written into d->{mode, clamped, u_v}[phase]. v_cap is the
// voltage of the capacitor the leg's filter inductor feeds (the PCC here; the branch's own filter
// capacitor in the N-branch plant).
void ResolveLeg(double vdc_half_v, bool gates_enabled, double u_cmd_v, double i_f_a, double v_cap_v,
                int phase, LegDrive* d) noexcept;
// Diode commutation of one leg's current at the end of a step (see ApplyDiodeCommutation).
void CommutateLeg(LegMode mode, double* i_f_a) noexcept;

// Leg behaviour over one step (see LegMode), decided from the inputs and the state at the step start.
//   gates on : u = clamp(u_cmd, -vdc_half, +vdc_half); clamped = |u_cmd| > vdc_half.
//   gates off: i_f > 0 -> lower diode, u = -vdc_half; i_f < 0 -> upper diode, u = +vdc_half;
//              i_f == 0 -> blocked while |v_pcc| <= vdc_half (u reported as v_pcc), else the diode
//              that v_pcc forward-biases starts conducting (rectifier).
LegDrive ResolveLegDrive(const PlantParams& p, const PlantInputs& in, const StateVector& x) noexcept;

// Diode commutation at the end of a step: a diode-conducting current that crossed zero during the
// step is set to exactly 0 (the diode cannot conduct in reverse); the next step then starts blocked.
// Approximation: the crossing is detected at the step end, not located inside the step, so the
// current overshoots zero by at most |di_f/dt| * Ts (<= (vdc_half + |v_pcc|) / Lf * Ts, ~ 5 A/ms *
// 50 us = 0.25 A worst case at the defaults, typically far less) for the remainder of that one step.
void ApplyDiodeCommutation(const LegDrive& drive, StateVector* x_end) noexcept;

// The linear model x' = A x + B [u_abc; e_abc] and its per-phase blocks.
class PlantModel {
 public:
  explicit PlantModel(const PlantParams& p);  // calls CheckPlantParams (may throw)

  const PlantParams& params() const noexcept { return p_; }

  // Continuous-time state space (block diagonal, one 4x4 block per phase).
  const SystemMatrix& A() const noexcept { return a_; }
  const InputMatrix& B() const noexcept { return b_; }
  // Per-phase blocks: x4' = Ap x4 + bu u + be e. `blocked` = the leg's i_f row is zeroed
  // (diodes blocking, i_f held at 0).
  PhaseMatrix PhaseA(int phase, bool blocked = false) const noexcept;
  PhaseVector PhaseBu(int phase, bool blocked = false) const noexcept;
  PhaseVector PhaseBe(int phase) const noexcept;

  // RHS f(x, u, e) for any integrator: u = applied leg voltages, e = grid source voltages [V].
  StateVector Derivative(const StateVector& x, const std::array<double, kPhases>& u_v,
                         const std::array<double, kPhases>& e_v) const noexcept;
  // Same, honouring the leg modes (a blocked leg has di_f/dt = 0).
  StateVector Derivative(const StateVector& x, const LegDrive& drive,
                         const std::array<double, kPhases>& e_v) const noexcept;
  // Raw per-phase RHS on plain arrays (used by the SUNDIALS RHS callback).
  void PhaseDerivative(int phase, const double* x4, double u_v, double e_v, bool blocked,
                       double* dx4) const noexcept;

  // Energy stored in Lf, C, Lg, L_load [J].
  double StoredEnergy(const StateVector& x) const noexcept;
  // Power dissipated in Rf, Rg, R_load [W].
  double DissipatedPower(const StateVector& x) const noexcept;
  // Power delivered by the inverter legs (sum u*i_f) and by the grid sources (sum e*i_g) [W].
  double InverterPower(const StateVector& x, const std::array<double, kPhases>& u_v) const noexcept;
  double GridPower(const StateVector& x, const std::array<double, kPhases>& e_v) const noexcept;

 private:
  PlantParams p_;
  SystemMatrix a_;
  InputMatrix b_;
};

}  // namespace svoc::plant
