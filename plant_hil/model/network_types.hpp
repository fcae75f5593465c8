// N-branch virtual plant (microgrid): shared types (parameters, state layout, inputs, measurements).
// The single-inverter plant of plant_types.hpp is the special case N = 1, no line impedance,
// breaker closed, one bus load (NetworkFromPlant); network_model.hpp has the equations.
//
// Circuit, per phase x in {a, b, c} (4-wire: dc midpoints, load star points and the grid-emulator
// neutral are ONE node n, so the phases are independent single-phase circuits):
//
//   inverter k:  u_k --[Rf_k]--[Lf_k]--> F_k --[Rl_k]--[Ll_k]--> BUS        (k = 1..N, N <= 4)
//                                         |
//                                       Cf_k (to n)      line impedance 0: F_k IS the bus
//   loads j:     BUS --[R_j]--[L_j]-- n                    (j = 1..M, M <= 4; per phase, switchable)
//   bus:         BUS --C_bus-- n                            (extra bus capacitance, may be 0)
//   grid:        e(t) --[Rg]--[Lg]--> G --|breaker|-- BUS,  G --Cg-- n
//
// With the breaker pole closed G and BUS are one node (Cg on the bus, as in the single-inverter
// plant); open, G is a node of its own and no current crosses the breaker.
//
// SIGN CONVENTIONS (as plant_types.hpp): i_f,k positive out of inverter k; i_line,k positive from F_k
// to the bus; i_g positive from the grid source into G; i_load,j positive from the bus to n; the
// breaker current positive from G into the bus. Voltages w.r.t. n.
//
// State layout: one block of `slots` values per phase, global index = slots * phase + slot. Slot
// order inside a block: for each branch k: i_f,k then (line branches only) v_cf,k, i_line,k; then
// v_bus, i_g, i_load,1..M, v_g (grid side of the breaker). For N = 1 without a line and M = 1 the
// first four slots are the single-inverter plant's [i_f, v_pcc, i_g, i_load].
// A slot that does not take part in the present topology is held: v_g while the pole is closed
// (it reads as v_bus), i_g and v_g while the pole is open with Cg = 0 (i_g = 0, v_g = e).
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "plant_hil/model/plant_types.hpp"

namespace svoc::plant {

inline constexpr int kMaxBranches = 4;
inline constexpr int kMaxLoads = 4;
inline constexpr int kMaxSlots = 3 * kMaxBranches + 3 + kMaxLoads;      // 19 per phase
inline constexpr int kMaxNetworkStates = kPhases * kMaxSlots;          // 57

// Plain state vector of the network: dynamic length (3 * slots), storage inline (no heap).
using NetworkState = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxNetworkStates, 1>;

// One inverter branch. Line impedance: both 0 = none (Cf_k on the bus); else line_l_h > 0.
struct BranchParams {
  double lf_h = 2e-3;        // inverter-side filter inductor
  double rf_ohm = 0.1;       // its series resistance
  double cf_f = 20e-6;       // filter capacitor (at F_k; on the bus without a line)
  double line_r_ohm = 0.0;   // line (cable / coupling) resistance F_k -> bus
  double line_l_h = 0.0;     // line inductance F_k -> bus
  double vdc_half_v = 100.0; // each half of this inverter's split dc link (stiff)
  double rating_va = 1000.0; // rated apparent power (three-phase). Not used by the equations (the
                             // averaged leg only clamps at +-Vdc/2): the controller's rating,
                             // carried here so sharing ratios and setpoints can refer to it
  bool has_line() const { return line_l_h > 0.0 || line_r_ohm > 0.0; }
};

// One switchable three-phase load bank on the bus: per phase an RL branch and a contactor.
struct BusLoadParams {
  std::array<LoadParams, kPhases> phase{};  // enabled = contactor closed
};

// Grid emulator output stage: source e(t), Lg + Rg to node G, Cg from G to n.
struct GridBranchParams {
  double lg_h = 2e-3;
  double rg_ohm = 0.1;
  double cg_f = 20e-6;
};

// How an open command interrupts a current.
enum class Interrupt : std::uint8_t {
  kAtCurrentZero,  // each pole (contactor) opens at the first current zero, like an AC breaker
  kForced,         // all poles open at once; a current in Lg commutates into Cg (chopped if Cg = 0)
};

struct NetworkParams {
  int n_branches = 1;
  std::array<BranchParams, kMaxBranches> branch{};
  GridBranchParams grid{};
  double bus_c_f = 0.0;  // extra bus capacitance (cable, EMI filter) [F]
  int n_loads = 1;
  std::array<BusLoadParams, kMaxLoads> load{};
  bool breaker_closed = true;  // initial state of the breaker
  Interrupt breaker_interrupt = Interrupt::kAtCurrentZero;  // default of OpenBreaker()
  double ts_s = 50e-6;
  double grid_v_rms = 50.0;
  double grid_hz = 50.0;
};

// The single-inverter plant as a network: one branch (Lf, Rf, Cf, Vdc of p, no line), the grid
// stage of p, its per-phase RL load as bus load 1, breaker closed.
NetworkParams NetworkFromPlant(const PlantParams& p, double rating_va = 1000.0);

// Where each quantity lives in a phase block (-1: no such slot).
struct NetworkLayout {
  int n_branches = 0;
  int n_loads = 0;
  int slots = 0;  // per phase
  std::array<int, kMaxBranches> i_f{};
  std::array<int, kMaxBranches> v_cf{};    // line branches only
  std::array<int, kMaxBranches> i_line{};  // line branches only
  int v_bus = -1;
  int i_g = -1;
  std::array<int, kMaxLoads> i_load{};
  int v_g = -1;
  int states() const { return kPhases * slots; }
  int Index(int phase, int slot) const { return slots * phase + slot; }
};

NetworkLayout MakeNetworkLayout(const NetworkParams& p);

// State of one breaker pole or load contactor.
enum class PoleState : std::uint8_t {
  kClosed,
  kOpening,  // commanded open, still conducting until its current crosses zero
  kOpen,
};

// Inputs held over one macro step: one PlantInputs per inverter branch (unused entries ignored).
struct NetworkInputs {
  std::array<PlantInputs, kMaxBranches> branch{};
};

// Leg behaviour of every branch over the last step.
using NetworkDrive = std::array<LegDrive, kMaxBranches>;

// Sampled at t_s = t0 + sample * Ts. Per branch: what that inverter's board would send (its own
// filter-capacitor voltage as v_pcc_v, its inverter-side inductor current, its dc link, the grid
// source), plus the truth fields of PlantMeasurements (i_grid_a = grid inductor current, i_load_a =
// total bus load current).
struct NetworkMeasurements {
  std::uint64_t sample = 0;
  double t_s = 0.0;
  int n_branches = 0;
  int n_loads = 0;
  std::array<PlantMeasurements, kMaxBranches> branch{};
  std::array<double, kPhases> v_bus_v{};        // PCC bus
  std::array<double, kPhases> v_grid_side_v{};  // node G (= v_bus while the pole is closed)
  std::array<double, kPhases> v_breaker_v{};    // across the breaker, v_grid_side - v_bus (sync check)
  std::array<PoleState, kPhases> breaker{};     // per pole
  bool breaker_closed = true;                   // every pole closed
  std::array<double, kPhases> e_grid_v{};       // grid-emulator source
  // Truth:
  std::array<double, kPhases> i_breaker_a{};    // through the breaker, G -> bus (exactly 0 when open)
  std::array<double, kPhases> i_grid_a{};       // grid-emulator inductor Lg
  std::array<std::array<double, kPhases>, kMaxLoads> i_load_a{};
  std::array<std::array<double, kPhases>, kMaxBranches> i_line_a{};  // = i_f for a branch without line
};

}  // namespace svoc::plant
