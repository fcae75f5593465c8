// Analytic sinusoidal steady state of the plant circuit (complex impedances), for tests and for
// starting a run in steady state. Phasor convention: x(t) = Re(X * exp(j*omega*t)), |X| = PEAK value.
// Not real-time safe concerns: none (pure, no allocation), but meant for set-up.
#pragma once

#include <array>
#include <complex>

#include "plant_hil/model/grid_emulator.hpp"
#include "plant_hil/model/network_model.hpp"
#include "plant_hil/model/plant_types.hpp"

namespace svoc::plant {

using Phasor = std::complex<double>;
using PhasorSet = std::array<Phasor, kPhases>;

struct PhaseSteadyState {
  Phasor i_f, v_pcc, i_g, i_load;  // peak phasors (sign conventions of plant_types.hpp)
};

// One phase driven by leg voltage phasor U and grid source phasor E at omega [rad/s]:
//   V = (U/Zf + E/Zg) / (1/Zf + 1/Zg + j*omega*C + 1/Zload),  Zf = Rf + j*omega*Lf, ...
PhaseSteadyState SolvePhaseSteadyState(const PlantParams& p, int phase, Phasor u_v, Phasor e_v,
                                       double omega_rad_s);

// Instantaneous state at time t for the three phases driven by u[] and e[].
StateVector SteadyStateAt(const PlantParams& p, const PhasorSet& u_v, const PhasorSet& e_v,
                          double omega_rad_s, double t_s);

// The grid emulator's present sinusoid at t0 as phasors referenced to t0 (amplitudes and angles of
// its Status()), and its angular frequency (phase a's) in *omega_rad_s. Assumes no ramp in progress.
PhasorSet GridPhasorsAt(const GridEmulator& grid, double t0_s, double* omega_rad_s);

// Balanced nominal grid phasors sqrt(2)*V_nom * exp(j*{0, -120, +120} deg) (GridEmulator at t=0).
PhasorSet NominalGridPhasors(const PlantParams& p);

// ---- N-branch network (network_types.hpp), in the model's PRESENT topology (breaker poles, load
// contactors; an opening pole still conducts), every leg driven ----
// Nodal analysis per phase: unknown node voltages V_bus, V_F,k (line branches) and V_G (pole open,
// Cg > 0); admittances 1/(Rf + jwLf), 1/(Rl + jwLl), 1/(Rg + jwLg), 1/(R_j + jwL_j), jwC; sources
// U_k behind Rf_k + jwLf_k and E behind Rg + jwLg. Returns the peak phasor of every slot of the
// phase block (held slots as the stepper holds them: V_G = V_bus while closed; i_g = 0, V_G = E
// with the pole open and Cg = 0).
using BranchPhasors = std::array<Phasor, kMaxBranches>;
using SlotPhasors = std::array<Phasor, kMaxSlots>;
SlotPhasors SolveNetworkPhaseSteadyState(const NetworkModel& m, int phase, const BranchPhasors& u_v,
                                         Phasor e_v, double omega_rad_s);

// Instantaneous network state at time t: branch k, phase x driven by u_v[k][x].
NetworkState NetworkSteadyStateAt(const NetworkModel& m, const std::array<PhasorSet, kMaxBranches>& u_v,
                                  const PhasorSet& e_v, double omega_rad_s, double t_s);

// Fundamental of a sinusoid U sampled every ts and held (ZOH):
//   U * sinc(omega*ts/2) * exp(-j*omega*ts/2), sinc(x) = sin(x)/x  (gain and half-sample delay).
Phasor ZohFundamental(Phasor u_v, double omega_rad_s, double ts_s);

}  // namespace svoc::plant
