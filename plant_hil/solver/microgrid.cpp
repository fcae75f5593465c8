#include "plant_hil/solver/microgrid.hpp"

#include <cmath>
#include <numbers>

#include "plant_hil/model/network_exact_stepper.hpp"
#include "plant_hil/solver/network_arkode_stepper.hpp"

namespace svoc::plant {

std::unique_ptr<NetworkStepper> MakeNetworkStepper(const NetworkParams& p, const PlantSolverOptions& s,
                                                   const GridEmulator& grid) {
  if (s.kind == PlantSolverKind::kExact) return std::make_unique<NetworkExactStepper>(p, grid);
  return std::make_unique<NetworkArkodeStepper>(p, grid, s.arkode_step_s);
}

MicrogridPlant::MicrogridPlant(const NetworkParams& p, const PlantSolverOptions& s)
    : grid_(p.grid_v_rms, p.grid_hz), stepper_(MakeNetworkStepper(p, s, grid_)) {
  Reset();
}

bool MicrogridPlant::Reset(const NetworkState& x0, double t0_s) noexcept {
  if (!stepper_->Reset(x0, t0_s)) return false;
  energy_ = NetworkEnergy{};
  energy_.stored_initial_j = energy_.stored_j = model().StoredEnergy(x0);
  last_gates_enabled_.fill(true);
  return true;
}

void MicrogridPlant::Reset(double t0_s) noexcept {
  Reset(NetworkState::Zero(layout().states()), t0_s);
}

void MicrogridPlant::RestoreInitialTopology() noexcept {
  stepper_->RestoreInitialTopology();
  Rebook();
}

void MicrogridPlant::ResetToSteadyState(const std::array<PhasorSet, kMaxBranches>& u_v,
                                        double t0_s) noexcept {
  double w = 0.0;
  const PhasorSet e = GridPhasorsAt(grid_, t0_s, &w);
  Reset(NetworkSteadyStateAt(model(), u_v, e, w, 0.0), t0_s);
}

void MicrogridPlant::Rebook() noexcept {
  energy_.stored_j = model().StoredEnergy(stepper_->state());
  energy_.switching_j = stepper_->switching_loss_j();
}

bool MicrogridPlant::OpenBreaker(Interrupt how) noexcept {
  const bool r = stepper_->OpenBreaker(how);
  Rebook();
  return r;
}

bool MicrogridPlant::CloseBreaker() noexcept {
  const bool r = stepper_->CloseBreaker();
  Rebook();
  return r;
}

bool MicrogridPlant::SetLoad(int j, int phase, const LoadParams& l, Interrupt how) noexcept {
  const bool r = stepper_->SetLoad(j, phase, l, how);
  Rebook();
  return r;
}

bool MicrogridPlant::SetLoad(int j, const BusLoadParams& l, Interrupt how) noexcept {
  // Validate all three first so that a refused value changes nothing.
  for (int ph = 0; ph < kPhases; ++ph) {
    if (!stepper_->AcceptsLoad(j, ph, l.phase[ph])) return false;
  }
  bool ok = true;
  for (int ph = 0; ph < kPhases; ++ph) ok = stepper_->SetLoad(j, ph, l.phase[ph], how) && ok;
  Rebook();
  return ok;
}

StepStatus MicrogridPlant::Step(const NetworkInputs& in) noexcept {
  const NetworkState x0 = stepper_->state();
  const double t0 = stepper_->t_s();
  // Powers at the step start in the topology the step runs in (a change at its end is booked by
  // the stepper).
  const double p_diss0 = model().DissipatedPower(x0);
  const double p_grid0 = model().GridPower(x0, grid_.Voltages(t0));
  const StepStatus st = stepper_->Step(in);
  if (st != StepStatus::kOk) return st;
  const NetworkState& x1 = stepper_->state();
  const double t1 = stepper_->t_s();
  const double ts = t1 - t0;
  const NetworkLayout& lay = layout();
  const NetworkDrive& d = stepper_->last_drive();
  double p_inv = 0.0;  // u held: mean power = u * mean(i_f)
  for (int k = 0; k < lay.n_branches; ++k) {
    for (int ph = 0; ph < kPhases; ++ph) {
      if (d[k].mode[ph] == LegMode::kBlocked) continue;
      const int i = lay.Index(ph, lay.i_f[k]);
      p_inv += d[k].u_v[ph] * 0.5 * (x0(i) + x1(i));
    }
    last_gates_enabled_[k] = in.branch[k].gates_enabled;
  }
  energy_.inverter_j += p_inv * ts;
  energy_.grid_j += 0.5 * (p_grid0 + model().GridPower(x1, grid_.Voltages(t1))) * ts;
  energy_.dissipated_j += 0.5 * (p_diss0 + model().DissipatedPower(x1)) * ts;
  Rebook();
  return st;
}

PlantMeasurements MicrogridPlant::MeasureBranch(int k) const noexcept {
  PlantMeasurements out;
  const NetworkLayout& lay = layout();
  out.sample = stepper_->sample();
  out.t_s = stepper_->t_s();
  if (k < 0 || k >= lay.n_branches) return out;  // no such branch: zeros, v_dc 0
  const NetworkModel& m = model();
  const NetworkState& xs = stepper_->state();
  const LegDrive& d = stepper_->last_drive()[k];
  out.v_dc_v = 2.0 * params().branch[k].vdc_half_v;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double* x = xs.data() + lay.Index(ph, 0);
    out.i_inv_a[ph] = x[lay.i_f[k]];
    out.v_pcc_v[ph] = m.BranchCapVoltage(k, x);
    out.v_grid_v[ph] = grid_.Voltage(ph, out.t_s);
    out.i_grid_a[ph] = x[lay.i_g];
    out.i_load_a[ph] = m.LoadCurrentSum(ph, x);
    out.u_leg_v[ph] = d.u_v[ph];
    out.clamp_active[ph] = d.clamped[ph];
  }
  out.gates_enabled = last_gates_enabled_[k];
  return out;
}

bool MicrogridPlant::BreakerClosed() const noexcept {
  const NetworkModel& m = model();
  for (int ph = 0; ph < kPhases; ++ph) {
    if (m.breaker(ph) != PoleState::kClosed) return false;
  }
  return true;
}

NetworkMeasurements MicrogridPlant::Measure() const noexcept {
  NetworkMeasurements out;
  const NetworkLayout& lay = layout();
  const NetworkModel& m = model();
  const NetworkState& xs = stepper_->state();
  out.sample = stepper_->sample();
  out.t_s = stepper_->t_s();
  out.n_branches = lay.n_branches;
  out.n_loads = lay.n_loads;
  for (int k = 0; k < lay.n_branches; ++k) out.branch[k] = MeasureBranch(k);
  out.breaker_closed = true;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double* x = xs.data() + lay.Index(ph, 0);
    const double e = grid_.Voltage(ph, out.t_s);
    out.e_grid_v[ph] = e;
    out.v_bus_v[ph] = x[lay.v_bus];
    out.v_grid_side_v[ph] = m.GridSideVoltage(ph, x, e);
    out.v_breaker_v[ph] = out.v_grid_side_v[ph] - out.v_bus_v[ph];
    out.breaker[ph] = m.breaker(ph);
    out.breaker_closed = out.breaker_closed && m.breaker(ph) == PoleState::kClosed;
    out.i_breaker_a[ph] = m.BreakerCurrent(ph, x);
    out.i_grid_a[ph] = x[lay.i_g];
    for (int j = 0; j < lay.n_loads; ++j) out.i_load_a[j][ph] = x[lay.i_load[j]];
    for (int k = 0; k < lay.n_branches; ++k) out.i_line_a[k][ph] = m.BranchLineCurrent(k, x);
  }
  return out;
}

}  // namespace svoc::plant
