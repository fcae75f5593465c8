// N-branch virtual plant: the continuous-time equations and the switchable topology (pure math, no
// integrator). Circuit, sign conventions and state layout: network_types.hpp.
//
// Equations per phase (x = one phase block; "node of k" = F_k for a line branch, else the bus):
//   Lf_k  di_f,k/dt   = u_k - Rf_k i_f,k - v_node(k)            (0 while leg k is blocked)
//   Cf_k  dv_cf,k/dt  = i_f,k - i_line,k                        (line branches)
//   Ll_k  di_line,k/dt = v_cf,k - Rl_k i_line,k - v_bus         (line branches)
//   C_bus dv_bus/dt   = sum_k i_in,k [+ i_g if the pole conducts] - sum_{j conducting} i_load,j
//                       i_in,k = i_f,k (no line) or i_line,k;  C_bus = sum_{no line} Cf_k + bus_c_f
//                       [+ Cg while the pole conducts]
//   Lg    di_g/dt     = e - Rg i_g - v_g,   v_g = v_bus while the pole conducts
//   Cg    dv_g/dt     = i_g                                      (pole open, Cg > 0)
//         i_g = 0, v_g = e                                       (pole open, Cg = 0: no grid-side node)
//   L_j   di_load,j/dt = v_bus - R_j i_load,j                     (contactor conducting, else 0)
// With one branch without a line, one load and the pole closed these are, term by term and in the
// same floating-point order, the single-inverter plant's equations (plant_model.hpp).
//
// Topology (breaker pole and load contactor states, load values) is held here and changed only by
// NetworkStepper. Real-time safety: everything is noexcept and allocation-free except the
// constructor and CheckNetworkParams (throw std::invalid_argument).
#pragma once

#include "plant_hil/model/network_types.hpp"

namespace svoc::plant {

using SlotMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSlots, kMaxSlots>;
using SlotInputMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSlots, kMaxBranches>;
using SlotVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSlots, 1>;

// Throws std::invalid_argument naming the field: counts 1..4 / 0..4, L, C > 0, R >= 0, a line with
// R > 0 needs L > 0, enabled loads R >= 0 and L > 0, the bus keeps a capacitance with the breaker
// open (some branch without a line, or bus_c_f > 0), Ts, Vdc, grid nominal > 0.
void CheckNetworkParams(const NetworkParams& p);
// Physical check of one load value (finite; enabled: R >= 0, L > 0). Real-time safe.
bool LoadValueValid(const LoadParams& l) noexcept;

// One phase's linear model over ALL slots: x' = A x + Bu u + be e (held slots have zero rows).
struct PhaseSystem {
  SlotMatrix a;
  SlotInputMatrix bu;  // column k = branch k's leg voltage
  SlotVector be;
};

class NetworkModel {
 public:
  explicit NetworkModel(const NetworkParams& p);  // calls CheckNetworkParams (may throw)

  const NetworkParams& params() const noexcept { return p_; }
  const NetworkLayout& layout() const noexcept { return lay_; }

  // ---- topology (NetworkStepper changes it) ----
  PoleState breaker(int phase) const noexcept { return breaker_[phase]; }
  bool pole_conducts(int phase) const noexcept { return breaker_[phase] != PoleState::kOpen; }
  const LoadParams& load(int j, int phase) const noexcept { return load_[j][phase]; }
  bool load_opening(int j, int phase) const noexcept { return load_opening_[j][phase]; }
  void set_breaker(int phase, PoleState s) noexcept { breaker_[phase] = s; }
  void set_load(int j, int phase, const LoadParams& l) noexcept { load_[j][phase] = l; }
  void set_load_opening(int j, int phase, bool opening) noexcept { load_opening_[j][phase] = opening; }
  void RestoreInitialTopology() noexcept;

  // Bus node capacitance with the pole conducting / open [F].
  double c_bus_closed_f() const noexcept { return c_closed_; }
  double c_bus_open_f() const noexcept { return c_open_; }
  double c_bus_f(int phase) const noexcept { return pole_conducts(phase) ? c_closed_ : c_open_; }
  // Has node G its own state (pole open and Cg > 0)?
  bool grid_node_live(int phase) const noexcept { return !pole_conducts(phase) && p_.grid.cg_f > 0.0; }
  // Integrated slots of a phase in the present topology (the others are held, see network_types).
  bool SlotActive(int phase, int slot) const noexcept;
  int ActiveSlots(int phase, std::array<int, kMaxSlots>* slots) const noexcept;  // returns count

  // ---- equations (x, dx: one phase block) ----
  void PhaseDerivative(int phase, const double* x, const NetworkDrive& d, double e_v,
                       double* dx) const noexcept;
  // Bit k of blocked_mask: leg k of this phase is blocked.
  void BuildPhaseSystem(int phase, unsigned blocked_mask, PhaseSystem* s) const noexcept;

  // ---- derived quantities (x: one phase block) ----
  double BusInflow(int phase, const double* x) const noexcept;        // C_bus dv_bus/dt [A]
  double BreakerCurrent(int phase, const double* x) const noexcept;   // G -> bus; 0 when open
  double BranchCapVoltage(int k, const double* x) const noexcept;     // branch k's Cf
  double BranchLineCurrent(int k, const double* x) const noexcept;    // into the bus
  double GridSideVoltage(int phase, const double* x, double e_v) const noexcept;
  double LoadCurrentSum(int phase, const double* x) const noexcept;   // total bus load current

  // ---- energy (whole state) ----
  double StoredEnergy(const NetworkState& x) const noexcept;     // Lf, Cf, Ll, C_bus, Lg, Cg, L_load [J]
  double DissipatedPower(const NetworkState& x) const noexcept;  // Rf, Rl, Rg, R_load [W]
  double GridPower(const NetworkState& x, const std::array<double, kPhases>& e_v) const noexcept;

 private:
  double NodeVoltage(int k, const double* x) const noexcept { return x[node_slot_[k]]; }
  void StampBranch(int k, bool blocked, double c, PhaseSystem* s) const noexcept;

  NetworkParams p_;
  NetworkLayout lay_;
  std::array<int, kMaxBranches> node_slot_{};  // slot of the voltage branch k's Lf feeds
  double c_closed_ = 0.0, c_open_ = 0.0;
  std::array<PoleState, kPhases> breaker_{};
  std::array<std::array<LoadParams, kPhases>, kMaxLoads> load_{};
  std::array<std::array<bool, kPhases>, kMaxLoads> load_opening_{};
};

// Leg drive of every branch from the inputs and the state at the step start (ResolveLeg per leg,
// with the branch's own dc link and capacitor voltage).
NetworkDrive ResolveNetworkDrive(const NetworkModel& m, const NetworkInputs& in,
                                 const NetworkState& x) noexcept;

}  // namespace svoc::plant
