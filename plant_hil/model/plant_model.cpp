#include "plant_hil/model/plant_model.hpp"

#include <cmath>
#include <stdexcept>

namespace svoc::plant {

const char* ToString(StepStatus s) {
  switch (s) {
    case StepStatus::kOk: return "ok";
    case StepStatus::kBadInput: return "bad input (non-finite command)";
    case StepStatus::kSolverError: return "solver error";
    case StepStatus::kNonFinite: return "non-finite result";
  }
  return "?";
}

namespace {
void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("PlantParams: " + what);
}
bool Pos(double v) { return std::isfinite(v) && v > 0.0; }
bool NonNeg(double v) { return std::isfinite(v) && v >= 0.0; }
}  // namespace

void CheckPlantParams(const PlantParams& p) {
  Require(Pos(p.lf_h), "lf_h must be finite and > 0");
  Require(NonNeg(p.rf_ohm), "rf_ohm must be finite and >= 0");
  Require(NonNeg(p.cf_f), "cf_f must be finite and >= 0");
  Require(Pos(p.lg_h), "lg_h must be finite and > 0");
  Require(NonNeg(p.rg_ohm), "rg_ohm must be finite and >= 0");
  Require(NonNeg(p.cg_f), "cg_f must be finite and >= 0");
  Require(Pos(p.c_pcc_f()), "cf_f + cg_f must be > 0 (the PCC node needs a capacitance)");
  for (int ph = 0; ph < kPhases; ++ph) {
    const LoadParams& l = p.load[ph];
    if (!l.enabled) continue;
    Require(NonNeg(l.r_ohm), "load[" + std::to_string(ph) + "].r_ohm must be finite and >= 0");
    Require(Pos(l.l_h), "load[" + std::to_string(ph) + "].l_h must be finite and > 0");
  }
  Require(Pos(p.vdc_half_v), "vdc_half_v must be finite and > 0");
  Require(Pos(p.ts_s), "ts_s must be finite and > 0");
  Require(Pos(p.grid_v_rms), "grid_v_rms must be finite and > 0");
  Require(Pos(p.grid_hz), "grid_hz must be finite and > 0");
}

void ResolveLeg(double vh, bool gates_enabled, double u_cmd, double i_f, double v_cap, int phase,
                LegDrive* d) noexcept {
  if (gates_enabled) {
    d->mode[phase] = LegMode::kDriven;
    d->clamped[phase] = std::abs(u_cmd) > vh;
    d->u_v[phase] = u_cmd > vh ? vh : (u_cmd < -vh ? -vh : u_cmd);
    return;
  }
  d->clamped[phase] = false;
  if (i_f > 0.0 || (i_f == 0.0 && v_cap < -vh)) {
    d->mode[phase] = LegMode::kLowerDiode;
    d->u_v[phase] = -vh;
  } else if (i_f < 0.0 || (i_f == 0.0 && v_cap > vh)) {
    d->mode[phase] = LegMode::kUpperDiode;
    d->u_v[phase] = vh;
  } else {
    d->mode[phase] = LegMode::kBlocked;
    d->u_v[phase] = v_cap;  // the open leg floats at the capacitor voltage (no current: no power)
  }
}

void CommutateLeg(LegMode mode, double* i_f) noexcept {
  switch (mode) {
    case LegMode::kLowerDiode:
      if (*i_f < 0.0) *i_f = 0.0;
      break;
    case LegMode::kUpperDiode:
      if (*i_f > 0.0) *i_f = 0.0;
      break;
    case LegMode::kBlocked:
      *i_f = 0.0;
      break;
    case LegMode::kDriven:
      break;
  }
}

LegDrive ResolveLegDrive(const PlantParams& p, const PlantInputs& in, const StateVector& x) noexcept {
  LegDrive d;
  for (int ph = 0; ph < kPhases; ++ph) {
    ResolveLeg(p.vdc_half_v, in.gates_enabled, in.u_inv_v[ph], x(StateIndex(ph, kIf)),
               x(StateIndex(ph, kVpcc)), ph, &d);
  }
  return d;
}

void ApplyDiodeCommutation(const LegDrive& drive, StateVector* x_end) noexcept {
  for (int ph = 0; ph < kPhases; ++ph) CommutateLeg(drive.mode[ph], &(*x_end)(StateIndex(ph, kIf)));
}

PlantModel::PlantModel(const PlantParams& p) : p_(p) {
  CheckPlantParams(p_);
  a_.setZero();
  b_.setZero();
  for (int ph = 0; ph < kPhases; ++ph) {
    const int o = kStatesPerPhase * ph;
    a_.block<kStatesPerPhase, kStatesPerPhase>(o, o) = PhaseA(ph);
    b_.block<kStatesPerPhase, 1>(o, ph) = PhaseBu(ph);
    b_.block<kStatesPerPhase, 1>(o, kPhases + ph) = PhaseBe(ph);
  }
}

PhaseMatrix PlantModel::PhaseA(int phase, bool blocked) const noexcept {
  PhaseMatrix a = PhaseMatrix::Zero();
  const double c = p_.c_pcc_f();
  if (!blocked) {
    a(kIf, kIf) = -p_.rf_ohm / p_.lf_h;
    a(kIf, kVpcc) = -1.0 / p_.lf_h;
  }
  a(kVpcc, kIf) = 1.0 / c;
  a(kVpcc, kIg) = 1.0 / c;
  a(kIg, kVpcc) = -1.0 / p_.lg_h;
  a(kIg, kIg) = -p_.rg_ohm / p_.lg_h;
  const LoadParams& l = p_.load[phase];
  if (l.enabled) {
    a(kVpcc, kIload) = -1.0 / c;
    a(kIload, kVpcc) = 1.0 / l.l_h;
    a(kIload, kIload) = -l.r_ohm / l.l_h;
  }
  return a;
}

PhaseVector PlantModel::PhaseBu(int /*phase*/, bool blocked) const noexcept {
  PhaseVector b = PhaseVector::Zero();
  if (!blocked) b(kIf) = 1.0 / p_.lf_h;
  return b;
}

PhaseVector PlantModel::PhaseBe(int /*phase*/) const noexcept {
  PhaseVector b = PhaseVector::Zero();
  b(kIg) = 1.0 / p_.lg_h;
  return b;
}

void PlantModel::PhaseDerivative(int phase, const double* x4, double u_v, double e_v, bool blocked,
                                 double* dx4) const noexcept {
  const double i_f = x4[kIf], v = x4[kVpcc], i_g = x4[kIg], i_l = x4[kIload];
  dx4[kIf] = blocked ? 0.0 : (u_v - p_.rf_ohm * i_f - v) / p_.lf_h;
  const LoadParams& l = p_.load[phase];
  dx4[kVpcc] = (i_f + i_g - (l.enabled ? i_l : 0.0)) / p_.c_pcc_f();
  dx4[kIg] = (e_v - p_.rg_ohm * i_g - v) / p_.lg_h;
  dx4[kIload] = l.enabled ? (v - l.r_ohm * i_l) / l.l_h : 0.0;
}

StateVector PlantModel::Derivative(const StateVector& x, const std::array<double, kPhases>& u_v,
                                   const std::array<double, kPhases>& e_v) const noexcept {
  StateVector dx;
  for (int ph = 0; ph < kPhases; ++ph) {
    const int o = kStatesPerPhase * ph;
    PhaseDerivative(ph, x.data() + o, u_v[ph], e_v[ph], false, dx.data() + o);
  }
  return dx;
}

StateVector PlantModel::Derivative(const StateVector& x, const LegDrive& drive,
                                   const std::array<double, kPhases>& e_v) const noexcept {
  StateVector dx;
  for (int ph = 0; ph < kPhases; ++ph) {
    const int o = kStatesPerPhase * ph;
    PhaseDerivative(ph, x.data() + o, drive.u_v[ph], e_v[ph], drive.mode[ph] == LegMode::kBlocked,
                    dx.data() + o);
  }
  return dx;
}

double PlantModel::StoredEnergy(const StateVector& x) const noexcept {
  double w = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double i_f = x(StateIndex(ph, kIf)), v = x(StateIndex(ph, kVpcc));
    const double i_g = x(StateIndex(ph, kIg)), i_l = x(StateIndex(ph, kIload));
    w += 0.5 * (p_.lf_h * i_f * i_f + p_.c_pcc_f() * v * v + p_.lg_h * i_g * i_g);
    if (p_.load[ph].enabled) w += 0.5 * p_.load[ph].l_h * i_l * i_l;
  }
  return w;
}

double PlantModel::DissipatedPower(const StateVector& x) const noexcept {
  double pw = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double i_f = x(StateIndex(ph, kIf)), i_g = x(StateIndex(ph, kIg));
    const double i_l = x(StateIndex(ph, kIload));
    pw += p_.rf_ohm * i_f * i_f + p_.rg_ohm * i_g * i_g;
    if (p_.load[ph].enabled) pw += p_.load[ph].r_ohm * i_l * i_l;
  }
  return pw;
}

double PlantModel::InverterPower(const StateVector& x,
                                 const std::array<double, kPhases>& u_v) const noexcept {
  double pw = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) pw += u_v[ph] * x(StateIndex(ph, kIf));
  return pw;
}

double PlantModel::GridPower(const StateVector& x,
                             const std::array<double, kPhases>& e_v) const noexcept {
  double pw = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) pw += e_v[ph] * x(StateIndex(ph, kIg));
  return pw;
}

}  // namespace svoc::plant
