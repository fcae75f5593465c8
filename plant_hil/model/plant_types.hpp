// Virtual plant: shared types (parameters, inputs, measurements, state layout).
//
// Circuit (per phase x in {a, b, c}; 4-wire: dc-link midpoint, load star point and grid-emulator
// neutral are ONE node "n", so the three phases are independent single-phase circuits that share
// only the dc link, which is modelled as two stiff sources of vdc_half_v each):
//
//   u_x --[Rf]--[Lf]--> PCC <--[Lg]--[Rg]-- e_x(t)          PCC --[R_load]--[L_load]-- n
//                        |
//                  C = Cf + Cg (inverter filter capacitor and grid-emulator output capacitor)
//                        |
//                        n
//
// SIGN CONVENTIONS (written once, used everywhere in plant_hil):
//   u_x     inverter leg voltage w.r.t. the dc midpoint n [V]
//   i_f     inverter-side inductor current [A], positive OUT of the inverter towards the PCC
//   v_pcc   PCC voltage w.r.t. n [V]
//   i_g     grid-emulator inductor current [A], positive FROM the grid source INTO the PCC
//   i_load  load current [A], positive from the PCC to n
//   e_x     grid-emulator source voltage w.r.t. n [V]
//   Powers are "delivered by" the source: p_inv = u*i_f, p_grid = e*i_g (both positive = into PCC).
//
// Equations (per phase):
//   Lf  di_f/dt    = u - Rf*i_f - v_pcc
//   C   dv_pcc/dt  = i_f + i_g - i_load
//   Lg  di_g/dt    = e - Rg*i_g - v_pcc
//   Ll  di_load/dt = v_pcc - Rl*i_load          (load disabled: branch open, i_load ignored)
//
// State vector layout (12 x 1): index = 4*phase + variable, phase a=0, b=1, c=2,
// variable kIf=0, kVpcc=1, kIg=2, kIload=3.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "io_drivers/sample_values.hpp"

namespace svoc::plant {

inline constexpr int kPhases = 3;
inline constexpr int kStatesPerPhase = 4;
inline constexpr int kStates = kPhases * kStatesPerPhase;  // 12
inline constexpr int kInputs = 6;                            // [u_a u_b u_c e_a e_b e_c]

enum StateVar : int { kIf = 0, kVpcc = 1, kIg = 2, kIload = 3 };
constexpr int StateIndex(int phase, StateVar var) { return kStatesPerPhase * phase + var; }

using StateVector = Eigen::Matrix<double, kStates, 1>;
using PhaseVector = Eigen::Matrix<double, kStatesPerPhase, 1>;
using PhaseMatrix = Eigen::Matrix<double, kStatesPerPhase, kStatesPerPhase>;
using SystemMatrix = Eigen::Matrix<double, kStates, kStates>;
using InputMatrix = Eigen::Matrix<double, kStates, kInputs>;

// RL load at the PCC of one phase (series R + L from PCC to n).
struct LoadParams {
  bool enabled = true;
  double r_ohm = 25.0;   // paper Table II range 5-100 ohm
  double l_h = 10e-3;    // paper Table II range 2-20 mH
};

// Physical parameters. Defaults = paper Table II plus the stated series resistances.
struct PlantParams {
  double lf_h = 2e-3;     // inverter filter inductor
  double rf_ohm = 0.1;    // series (copper + core loss) resistance of Lf
  double cf_f = 20e-6;    // inverter filter capacitor (at the PCC)
  double lg_h = 2e-3;     // grid-emulator filter inductor
  double rg_ohm = 0.1;    // series resistance of Lg
  double cg_f = 20e-6;    // grid-emulator output capacitor (at the PCC)
  std::array<LoadParams, kPhases> load{};
  double vdc_half_v = 100.0;  // each half of the split dc link (stiff source); total 2x
  double ts_s = 50e-6;        // macro step = controller sample period
  double grid_v_rms = 50.0;   // grid-emulator nominal phase voltage
  double grid_hz = 50.0;      // grid-emulator nominal frequency

  double c_pcc_f() const { return cf_f + cg_f; }
  double vdc_total_v() const { return 2.0 * vdc_half_v; }
};

enum class PlantSolverKind { kArkode, kExact };

struct PlantSolverOptions {
  PlantSolverKind kind = PlantSolverKind::kArkode;
  double arkode_step_s = 12.5e-6;  // fixed internal ERK step; must divide ts_s (default Ts/4)
};

// Inputs held constant over one macro step Ts.
struct PlantInputs {
  std::array<double, kPhases> u_inv_v{};  // commanded leg voltages w.r.t. the dc midpoint
  bool gates_enabled = true;              // false: bridge off, only the freewheeling diodes conduct
};

// How each inverter leg behaved during the last step.
enum class LegMode : std::uint8_t {
  kDriven,      // gates on: u = clamp(u_cmd, +-vdc_half)
  kLowerDiode,  // gates off, i_f > 0 (or being pulled positive): u = -vdc_half
  kUpperDiode,  // gates off, i_f < 0 (or being pulled negative): u = +vdc_half
  kBlocked,     // gates off, i_f == 0 and |v_pcc| <= vdc_half: i_f held at 0
};

struct LegDrive {
  std::array<double, kPhases> u_v{};        // leg voltage applied over the step
  std::array<LegMode, kPhases> mode{};      // conduction mode over the step
  std::array<bool, kPhases> clamped{};      // gates on and |u_cmd| > vdc_half
};

// What the real board would send (sampled at t_s = sample * Ts: i_inv_a = i_f, v_pcc_v, v_grid_v = the
// grid-emulator source e_x at t_s, v_dc_v = 2 x vdc_half), plus "truth" signals for logs.
static_assert(kPhases == 3, "board::SampleValues carries three phases");
struct PlantMeasurements : board::SampleValues {
  std::uint64_t sample = 0;                  // macro-step counter since Reset
  double t_s = 0.0;                          // sample instant (plant time)
  // Truth (not measured on the real board):
  std::array<double, kPhases> i_grid_a{};    // i_g
  std::array<double, kPhases> i_load_a{};
  std::array<double, kPhases> u_leg_v{};     // leg voltage applied over the PREVIOUS step
  std::array<bool, kPhases> clamp_active{};  // clamp active during the PREVIOUS step
  bool gates_enabled = true;                 // gate flag of the PREVIOUS step
};

enum class StepStatus : std::uint8_t {
  kOk,
  kBadInput,     // non-finite commanded voltage: the step was NOT taken
  kSolverError,  // integrator returned an error: state and time unchanged
  kNonFinite,    // the result was not finite: state and time unchanged
};

const char* ToString(StepStatus s);

}  // namespace svoc::plant
