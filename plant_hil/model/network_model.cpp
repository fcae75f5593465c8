#include "plant_hil/model/network_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "plant_hil/model/plant_model.hpp"

namespace svoc::plant {

namespace {
void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("NetworkParams: " + what);
}
bool Pos(double v) { return std::isfinite(v) && v > 0.0; }
bool NonNeg(double v) { return std::isfinite(v) && v >= 0.0; }

void CheckBranch(const BranchParams& b, const std::string& n) {
  Require(Pos(b.lf_h), n + ".lf_h must be finite and > 0");
  Require(NonNeg(b.rf_ohm), n + ".rf_ohm must be finite and >= 0");
  Require(NonNeg(b.line_r_ohm), n + ".line_r_ohm must be finite and >= 0");
  Require(NonNeg(b.line_l_h), n + ".line_l_h must be finite and >= 0");
  Require(!(b.line_r_ohm > 0.0 && b.line_l_h == 0.0),
          n + ".line_l_h must be > 0 when line_r_ohm > 0 (a purely resistive line is not modelled)");
  // Behind a line Cf_k is a node of its own and needs a capacitance; without one it may be 0 as
  // long as the bus has some (checked below).
  Require(b.has_line() ? Pos(b.cf_f) : NonNeg(b.cf_f),
          n + ".cf_f must be finite and " + (b.has_line() ? "> 0 (behind a line)" : ">= 0"));
  Require(Pos(b.vdc_half_v), n + ".vdc_half_v must be finite and > 0");
  Require(Pos(b.rating_va), n + ".rating_va must be finite and > 0");
}
}  // namespace

bool LoadValueValid(const LoadParams& l) noexcept {
  if (!std::isfinite(l.r_ohm) || !std::isfinite(l.l_h)) return false;
  return !l.enabled || (l.r_ohm >= 0.0 && l.l_h > 0.0);
}

void CheckNetworkParams(const NetworkParams& p) {
  Require(p.n_branches >= 1 && p.n_branches <= kMaxBranches, "n_branches must be 1..4");
  Require(p.n_loads >= 0 && p.n_loads <= kMaxLoads, "n_loads must be 0..4");
  double c_open = p.bus_c_f;
  for (int k = 0; k < p.n_branches; ++k) {
    CheckBranch(p.branch[k], "branch[" + std::to_string(k) + "]");
    if (!p.branch[k].has_line()) c_open += p.branch[k].cf_f;
  }
  Require(NonNeg(p.bus_c_f), "bus_c_f must be finite and >= 0");
  Require(Pos(c_open), "the bus needs a capacitance of its own with the breaker open: a branch "
                       "without line impedance (its Cf sits on the bus) or bus_c_f > 0");
  Require(Pos(p.grid.lg_h), "grid.lg_h must be finite and > 0");
  Require(NonNeg(p.grid.rg_ohm), "grid.rg_ohm must be finite and >= 0");
  Require(NonNeg(p.grid.cg_f), "grid.cg_f must be finite and >= 0");
  for (int j = 0; j < p.n_loads; ++j) {
    for (int ph = 0; ph < kPhases; ++ph) {
      Require(LoadValueValid(p.load[j].phase[ph]), "load[" + std::to_string(j) + "] phase " +
                                                       std::to_string(ph) +
                                                       ": r_ohm >= 0 and l_h > 0 (finite)");
    }
  }
  Require(Pos(p.ts_s), "ts_s must be finite and > 0");
  Require(Pos(p.grid_v_rms), "grid_v_rms must be finite and > 0");
  Require(Pos(p.grid_hz), "grid_hz must be finite and > 0");
}

NetworkParams NetworkFromPlant(const PlantParams& p, double rating_va) {
  NetworkParams n;
  n.n_branches = 1;
  BranchParams& b = n.branch[0];
  b.lf_h = p.lf_h;
  b.rf_ohm = p.rf_ohm;
  b.cf_f = p.cf_f;
  b.vdc_half_v = p.vdc_half_v;
  b.rating_va = rating_va;
  n.grid = GridBranchParams{p.lg_h, p.rg_ohm, p.cg_f};
  n.n_loads = 1;
  n.load[0].phase = p.load;
  n.ts_s = p.ts_s;
  n.grid_v_rms = p.grid_v_rms;
  n.grid_hz = p.grid_hz;
  return n;
}

NetworkLayout MakeNetworkLayout(const NetworkParams& p) {
  NetworkLayout l;
  l.n_branches = p.n_branches;
  l.n_loads = p.n_loads;
  l.i_f.fill(-1);
  l.v_cf.fill(-1);
  l.i_line.fill(-1);
  l.i_load.fill(-1);
  int s = 0;
  for (int k = 0; k < p.n_branches; ++k) {
    l.i_f[k] = s++;
    if (p.branch[k].has_line()) {
      l.v_cf[k] = s++;
      l.i_line[k] = s++;
    }
  }
  l.v_bus = s++;
  l.i_g = s++;
  for (int j = 0; j < p.n_loads; ++j) l.i_load[j] = s++;
  l.v_g = s++;
  l.slots = s;
  return l;
}

NetworkModel::NetworkModel(const NetworkParams& p) : p_(p) {
  CheckNetworkParams(p_);
  lay_ = MakeNetworkLayout(p_);
  // Summed in this order so that one branch without a line gives exactly Cf + Cg, the
  // single-inverter plant's PCC capacitance.
  double c = 0.0;
  for (int k = 0; k < p_.n_branches; ++k) {
    node_slot_[k] = p_.branch[k].has_line() ? lay_.v_cf[k] : lay_.v_bus;
    if (!p_.branch[k].has_line()) c += p_.branch[k].cf_f;
  }
  c_open_ = c + p_.bus_c_f;
  c_closed_ = c_open_ + p_.grid.cg_f;
  RestoreInitialTopology();
}

void NetworkModel::RestoreInitialTopology() noexcept {
  breaker_.fill(p_.breaker_closed ? PoleState::kClosed : PoleState::kOpen);
  for (int j = 0; j < kMaxLoads; ++j) {
    load_[j] = p_.load[j].phase;
    load_opening_[j].fill(false);
  }
}

bool NetworkModel::SlotActive(int phase, int slot) const noexcept {
  if (slot == lay_.v_g) return grid_node_live(phase);
  if (slot == lay_.i_g) return pole_conducts(phase) || p_.grid.cg_f > 0.0;
  return slot >= 0 && slot < lay_.slots;
}

int NetworkModel::ActiveSlots(int phase, std::array<int, kMaxSlots>* slots) const noexcept {
  int n = 0;
  for (int s = 0; s < lay_.slots; ++s) {
    if (SlotActive(phase, s)) (*slots)[n++] = s;
  }
  return n;
}

double NetworkModel::BusInflow(int phase, const double* x) const noexcept {
  // Order: branches, grid, loads (one branch, one load: i_f + i_g - i_load as in plant_model.cpp).
  double s = x[lay_.i_line[0] >= 0 ? lay_.i_line[0] : lay_.i_f[0]];
  for (int k = 1; k < p_.n_branches; ++k) s += x[lay_.i_line[k] >= 0 ? lay_.i_line[k] : lay_.i_f[k]];
  if (pole_conducts(phase)) s += x[lay_.i_g];
  for (int j = 0; j < p_.n_loads; ++j) {
    if (load_[j][phase].enabled) s -= x[lay_.i_load[j]];
  }
  return s;
}

void NetworkModel::PhaseDerivative(int phase, const double* x, const NetworkDrive& d, double e,
                                   double* dx) const noexcept {
  for (int k = 0; k < p_.n_branches; ++k) {
    const BranchParams& b = p_.branch[k];
    const int f = lay_.i_f[k];
    dx[f] = d[k].mode[phase] == LegMode::kBlocked
                ? 0.0
                : (d[k].u_v[phase] - b.rf_ohm * x[f] - NodeVoltage(k, x)) / b.lf_h;
    if (b.has_line()) {
      const int v = lay_.v_cf[k], il = lay_.i_line[k];
      dx[v] = (x[f] - x[il]) / b.cf_f;
      dx[il] = (x[v] - b.line_r_ohm * x[il] - x[lay_.v_bus]) / b.line_l_h;
    }
  }
  dx[lay_.v_bus] = BusInflow(phase, x) / c_bus_f(phase);
  const GridBranchParams& g = p_.grid;
  const int ig = lay_.i_g, vg = lay_.v_g;
  if (pole_conducts(phase)) {
    dx[ig] = (e - g.rg_ohm * x[ig] - x[lay_.v_bus]) / g.lg_h;
    dx[vg] = 0.0;
  } else if (g.cg_f > 0.0) {
    dx[ig] = (e - g.rg_ohm * x[ig] - x[vg]) / g.lg_h;
    dx[vg] = x[ig] / g.cg_f;
  } else {
    dx[ig] = 0.0;
    dx[vg] = 0.0;
  }
  for (int j = 0; j < p_.n_loads; ++j) {
    const LoadParams& l = load_[j][phase];
    const int il = lay_.i_load[j];
    dx[il] = l.enabled ? (x[lay_.v_bus] - l.r_ohm * x[il]) / l.l_h : 0.0;
  }
}

void NetworkModel::StampBranch(int k, bool blocked, double c, PhaseSystem* s) const noexcept {
  const BranchParams& b = p_.branch[k];
  const int f = lay_.i_f[k];
  if (!blocked) {
    s->a(f, f) = -b.rf_ohm / b.lf_h;
    s->a(f, node_slot_[k]) = -1.0 / b.lf_h;
    s->bu(f, k) = 1.0 / b.lf_h;
  }
  if (!b.has_line()) {
    s->a(lay_.v_bus, f) = 1.0 / c;
    return;
  }
  const int v = lay_.v_cf[k], il = lay_.i_line[k];
  s->a(v, f) = 1.0 / b.cf_f;
  s->a(v, il) = -1.0 / b.cf_f;
  s->a(il, v) = 1.0 / b.line_l_h;
  s->a(il, il) = -b.line_r_ohm / b.line_l_h;
  s->a(il, lay_.v_bus) = -1.0 / b.line_l_h;
  s->a(lay_.v_bus, il) = 1.0 / c;
}

void NetworkModel::BuildPhaseSystem(int phase, unsigned blocked_mask,
                                    PhaseSystem* s) const noexcept {
  const int n = lay_.slots;
  s->a.setZero(n, n);
  s->bu.setZero(n, p_.n_branches);
  s->be.setZero(n);
  const double c = c_bus_f(phase);
  for (int k = 0; k < p_.n_branches; ++k) StampBranch(k, ((blocked_mask >> k) & 1U) != 0U, c, s);
  const GridBranchParams& g = p_.grid;
  const int ig = lay_.i_g, vb = lay_.v_bus;
  if (pole_conducts(phase)) {
    s->a(vb, ig) = 1.0 / c;
    s->a(ig, vb) = -1.0 / g.lg_h;
    s->a(ig, ig) = -g.rg_ohm / g.lg_h;
    s->be(ig) = 1.0 / g.lg_h;
  } else if (g.cg_f > 0.0) {
    s->a(ig, lay_.v_g) = -1.0 / g.lg_h;
    s->a(ig, ig) = -g.rg_ohm / g.lg_h;
    s->a(lay_.v_g, ig) = 1.0 / g.cg_f;
    s->be(ig) = 1.0 / g.lg_h;
  }
  for (int j = 0; j < p_.n_loads; ++j) {
    const LoadParams& l = load_[j][phase];
    if (!l.enabled) continue;
    const int il = lay_.i_load[j];
    s->a(vb, il) = -1.0 / c;
    s->a(il, vb) = 1.0 / l.l_h;
    s->a(il, il) = -l.r_ohm / l.l_h;
  }
}

double NetworkModel::BreakerCurrent(int phase, const double* x) const noexcept {
  if (!pole_conducts(phase)) return 0.0;
  // G and the bus are one node: the pole carries i_g less what charges Cg, Cg's share of C_bus.
  return x[lay_.i_g] - p_.grid.cg_f * (BusInflow(phase, x) / c_closed_);
}

double NetworkModel::BranchCapVoltage(int k, const double* x) const noexcept {
  return NodeVoltage(k, x);
}

double NetworkModel::BranchLineCurrent(int k, const double* x) const noexcept {
  return x[lay_.i_line[k] >= 0 ? lay_.i_line[k] : lay_.i_f[k]];
}

double NetworkModel::GridSideVoltage(int phase, const double* x, double e) const noexcept {
  if (pole_conducts(phase)) return x[lay_.v_bus];
  return p_.grid.cg_f > 0.0 ? x[lay_.v_g] : e;
}

double NetworkModel::LoadCurrentSum(int phase, const double* x) const noexcept {
  (void)phase;
  if (p_.n_loads == 0) return 0.0;
  double s = x[lay_.i_load[0]];
  for (int j = 1; j < p_.n_loads; ++j) s += x[lay_.i_load[j]];
  return s;
}

double NetworkModel::StoredEnergy(const NetworkState& xs) const noexcept {
  double w = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double* x = xs.data() + lay_.Index(ph, 0);
    for (int k = 0; k < p_.n_branches; ++k) {
      const BranchParams& b = p_.branch[k];
      const double i = x[lay_.i_f[k]];
      w += 0.5 * b.lf_h * i * i;
      if (b.has_line()) {
        const double v = x[lay_.v_cf[k]], il = x[lay_.i_line[k]];
        w += 0.5 * (b.cf_f * v * v + b.line_l_h * il * il);
      }
    }
    const double vb = x[lay_.v_bus], ig = x[lay_.i_g];
    w += 0.5 * (c_bus_f(ph) * vb * vb + p_.grid.lg_h * ig * ig);
    if (grid_node_live(ph)) w += 0.5 * p_.grid.cg_f * x[lay_.v_g] * x[lay_.v_g];
    for (int j = 0; j < p_.n_loads; ++j) {
      const double il = x[lay_.i_load[j]];
      if (load_[j][ph].enabled) w += 0.5 * load_[j][ph].l_h * il * il;
    }
  }
  return w;
}

double NetworkModel::DissipatedPower(const NetworkState& xs) const noexcept {
  double pw = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double* x = xs.data() + lay_.Index(ph, 0);
    for (int k = 0; k < p_.n_branches; ++k) {
      const BranchParams& b = p_.branch[k];
      const double i = x[lay_.i_f[k]];
      pw += b.rf_ohm * i * i;
      if (b.has_line()) pw += b.line_r_ohm * x[lay_.i_line[k]] * x[lay_.i_line[k]];
    }
    pw += p_.grid.rg_ohm * x[lay_.i_g] * x[lay_.i_g];
    for (int j = 0; j < p_.n_loads; ++j) {
      const double il = x[lay_.i_load[j]];
      if (load_[j][ph].enabled) pw += load_[j][ph].r_ohm * il * il;
    }
  }
  return pw;
}

double NetworkModel::GridPower(const NetworkState& xs,
                               const std::array<double, kPhases>& e) const noexcept {
  double pw = 0.0;
  for (int ph = 0; ph < kPhases; ++ph) pw += e[ph] * xs(lay_.Index(ph, lay_.i_g));
  return pw;
}

NetworkDrive ResolveNetworkDrive(const NetworkModel& m, const NetworkInputs& in,
                                 const NetworkState& xs) noexcept {
  NetworkDrive d{};
  const NetworkLayout& lay = m.layout();
  for (int k = 0; k < lay.n_branches; ++k) {
    const PlantInputs& bi = in.branch[k];
    const double vh = m.params().branch[k].vdc_half_v;
    for (int ph = 0; ph < kPhases; ++ph) {
      const double* x = xs.data() + lay.Index(ph, 0);
      ResolveLeg(vh, bi.gates_enabled, bi.u_inv_v[ph], x[lay.i_f[k]], m.BranchCapVoltage(k, x), ph,
                 &d[k]);
    }
  }
  return d;
}

}  // namespace svoc::plant
