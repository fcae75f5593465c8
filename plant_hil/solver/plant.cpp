#include "plant_hil/solver/plant.hpp"

#include <cmath>
#include <numbers>

#include "plant_hil/model/exact_stepper.hpp"
#include "plant_hil/solver/arkode_stepper.hpp"

namespace svoc::plant {

std::unique_ptr<PlantStepper> MakePlantStepper(const PlantParams& p, const PlantSolverOptions& s,
                                               const GridEmulator& grid) {
  if (s.kind == PlantSolverKind::kExact) return std::make_unique<ExactPlantStepper>(p, grid);
  return std::make_unique<ArkodePlantStepper>(p, grid, s.arkode_step_s);
}

Plant::Plant(const PlantParams& p, const PlantSolverOptions& s)
    : grid_(p.grid_v_rms, p.grid_hz), stepper_(MakePlantStepper(p, s, grid_)) {
  Reset();
}

void Plant::Reset(const StateVector& x0, double t0_s) noexcept {
  stepper_->Reset(x0, t0_s);
  energy_ = EnergyAccount{};
  energy_.stored_initial_j = energy_.stored_j = stepper_->model().StoredEnergy(x0);
  last_gates_enabled_ = true;
}

void Plant::ResetToSteadyState(const PhasorSet& u_v, double t0_s) noexcept {
  double w = 0.0;
  const PhasorSet e = GridPhasorsAt(grid_, t0_s, &w);
  Reset(SteadyStateAt(params(), u_v, e, w, 0.0), t0_s);
}

StepStatus Plant::Step(const PlantInputs& in) noexcept {
  const StateVector x0 = stepper_->state();
  const double t0 = stepper_->t_s();
  const StepStatus st = stepper_->Step(in);
  if (st != StepStatus::kOk) return st;
  const StateVector& x1 = stepper_->state();
  const double t1 = stepper_->t_s();
  const double ts = t1 - t0;
  const PlantModel& m = stepper_->model();
  const LegDrive& d = stepper_->last_drive();
  double p_inv = 0.0;  // u held: mean power = u * mean(i_f)
  for (int ph = 0; ph < kPhases; ++ph) {
    if (d.mode[ph] == LegMode::kBlocked) continue;
    p_inv += d.u_v[ph] * 0.5 * (x0(StateIndex(ph, kIf)) + x1(StateIndex(ph, kIf)));
  }
  energy_.inverter_j += p_inv * ts;
  energy_.grid_j += 0.5 * (m.GridPower(x0, grid_.Voltages(t0)) + m.GridPower(x1, grid_.Voltages(t1))) * ts;
  energy_.dissipated_j += 0.5 * (m.DissipatedPower(x0) + m.DissipatedPower(x1)) * ts;
  energy_.stored_j = m.StoredEnergy(x1);
  last_gates_enabled_ = in.gates_enabled;
  return st;
}

PlantMeasurements Plant::Measure() const noexcept {
  PlantMeasurements out;
  const StateVector& x = stepper_->state();
  const LegDrive& d = stepper_->last_drive();
  out.sample = stepper_->sample();
  out.t_s = stepper_->t_s();
  out.v_dc_v = params().vdc_total_v();
  for (int ph = 0; ph < kPhases; ++ph) {
    out.i_inv_a[ph] = x(StateIndex(ph, kIf));
    out.v_pcc_v[ph] = x(StateIndex(ph, kVpcc));
    out.v_grid_v[ph] = grid_.Voltage(ph, out.t_s);
    out.i_grid_a[ph] = x(StateIndex(ph, kIg));
    out.i_load_a[ph] = x(StateIndex(ph, kIload));
    out.u_leg_v[ph] = d.u_v[ph];
    out.clamp_active[ph] = d.clamped[ph];
  }
  out.gates_enabled = last_gates_enabled_;
  return out;
}

}  // namespace svoc::plant
