#include "plant_hil/model/steady_state.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/LU>

namespace svoc::plant {

PhaseSteadyState SolvePhaseSteadyState(const PlantParams& p, int phase, Phasor u, Phasor e,
                                       double w) {
  const Phasor j(0.0, 1.0);
  const Phasor zf = p.rf_ohm + j * w * p.lf_h;
  const Phasor zg = p.rg_ohm + j * w * p.lg_h;
  const LoadParams& l = p.load[phase];
  const Phasor yl = l.enabled ? 1.0 / (l.r_ohm + j * w * l.l_h) : Phasor(0.0);
  const Phasor v = (u / zf + e / zg) / (1.0 / zf + 1.0 / zg + j * w * p.c_pcc_f() + yl);
  return PhaseSteadyState{(u - v) / zf, v, (e - v) / zg, v * yl};
}

StateVector SteadyStateAt(const PlantParams& p, const PhasorSet& u, const PhasorSet& e, double w,
                          double t) {
  StateVector x;
  const Phasor rot = std::polar(1.0, w * t);
  for (int ph = 0; ph < kPhases; ++ph) {
    const PhaseSteadyState s = SolvePhaseSteadyState(p, ph, u[ph], e[ph], w);
    x(StateIndex(ph, kIf)) = (s.i_f * rot).real();
    x(StateIndex(ph, kVpcc)) = (s.v_pcc * rot).real();
    x(StateIndex(ph, kIg)) = (s.i_g * rot).real();
    x(StateIndex(ph, kIload)) = (s.i_load * rot).real();
  }
  return x;
}

PhasorSet GridPhasorsAt(const GridEmulator& grid, double t0_s, double* omega_rad_s) {
  PhasorSet e;
  for (int ph = 0; ph < kPhases; ++ph) {
    const GridPhaseStatus s = grid.Status(ph, t0_s);
    e[ph] = std::polar(std::numbers::sqrt2 * s.amplitude_v_rms, s.theta_rad);
  }
  *omega_rad_s = 2.0 * std::numbers::pi * grid.Status(0, t0_s).frequency_hz;
  return e;
}

PhasorSet NominalGridPhasors(const PlantParams& p) {
  const double a = std::numbers::sqrt2 * p.grid_v_rms;
  const double d = std::numbers::pi / 180.0;
  return {std::polar(a, 0.0), std::polar(a, -120.0 * d), std::polar(a, 120.0 * d)};
}

namespace {
// Node numbering of one phase's nodal system: 0 = bus, then F_k of each line branch, then G.
struct Nodes {
  std::array<int, kMaxBranches> f{};  // node of F_k, or -1
  int g = -1;
  int count = 1;
};

Nodes NumberNodes(const NetworkModel& m, int phase) {
  Nodes n;
  n.f.fill(-1);
  for (int k = 0; k < m.params().n_branches; ++k) {
    if (m.params().branch[k].has_line()) n.f[k] = n.count++;
  }
  if (m.grid_node_live(phase)) n.g = n.count++;
  return n;
}
}  // namespace

SlotPhasors SolveNetworkPhaseSteadyState(const NetworkModel& m, int phase, const BranchPhasors& u,
                                         Phasor e, double w) {
  const NetworkParams& p = m.params();
  const NetworkLayout& lay = m.layout();
  const Phasor j(0.0, 1.0);
  const Nodes nd = NumberNodes(m, phase);
  Eigen::MatrixXcd y = Eigen::MatrixXcd::Zero(nd.count, nd.count);
  Eigen::VectorXcd inj = Eigen::VectorXcd::Zero(nd.count);
  auto between = [&y](int a, int b, Phasor adm) {  // admittance between nodes a and b
    y(a, a) += adm;
    y(b, b) += adm;
    y(a, b) -= adm;
    y(b, a) -= adm;
  };
  y(0, 0) += j * w * p.bus_c_f;
  for (int k = 0; k < p.n_branches; ++k) {
    const BranchParams& b = p.branch[k];
    const int node = nd.f[k] >= 0 ? nd.f[k] : 0;
    const Phasor yf = 1.0 / (b.rf_ohm + j * w * b.lf_h);
    y(node, node) += yf + j * w * b.cf_f;
    inj(node) += u[k] * yf;
    if (nd.f[k] >= 0) between(nd.f[k], 0, 1.0 / (b.line_r_ohm + j * w * b.line_l_h));
  }
  const Phasor yg = 1.0 / (p.grid.rg_ohm + j * w * p.grid.lg_h);
  if (m.pole_conducts(phase) || nd.g >= 0) {
    const int g = m.pole_conducts(phase) ? 0 : nd.g;
    y(g, g) += yg + j * w * p.grid.cg_f;
    inj(g) += e * yg;
  }
  std::array<Phasor, kMaxLoads> yl{};
  for (int l = 0; l < p.n_loads; ++l) {
    const LoadParams& ld = m.load(l, phase);
    yl[l] = ld.enabled ? 1.0 / (ld.r_ohm + j * w * ld.l_h) : Phasor(0.0);
    y(0, 0) += yl[l];
  }
  const Eigen::VectorXcd v = y.partialPivLu().solve(inj);

  SlotPhasors x{};
  const Phasor vb = v(0);
  x[lay.v_bus] = vb;
  for (int k = 0; k < p.n_branches; ++k) {
    const BranchParams& b = p.branch[k];
    const Phasor vn = nd.f[k] >= 0 ? v(nd.f[k]) : vb;
    x[lay.i_f[k]] = (u[k] - vn) / (b.rf_ohm + j * w * b.lf_h);
    if (nd.f[k] >= 0) {
      x[lay.v_cf[k]] = vn;
      x[lay.i_line[k]] = (vn - vb) / (b.line_r_ohm + j * w * b.line_l_h);
    }
  }
  const Phasor vg = m.pole_conducts(phase) ? vb : (nd.g >= 0 ? v(nd.g) : e);
  x[lay.v_g] = vg;
  x[lay.i_g] = (m.pole_conducts(phase) || nd.g >= 0) ? (e - vg) * yg : Phasor(0.0);
  for (int l = 0; l < p.n_loads; ++l) x[lay.i_load[l]] = vb * yl[l];
  return x;
}

NetworkState NetworkSteadyStateAt(const NetworkModel& m, const std::array<PhasorSet, kMaxBranches>& u,
                                  const PhasorSet& e, double w, double t) {
  const NetworkLayout& lay = m.layout();
  NetworkState x = NetworkState::Zero(lay.states());
  const Phasor rot = std::polar(1.0, w * t);
  for (int ph = 0; ph < kPhases; ++ph) {
    BranchPhasors ub{};
    for (int k = 0; k < lay.n_branches; ++k) ub[k] = u[k][ph];
    const SlotPhasors s = SolveNetworkPhaseSteadyState(m, ph, ub, e[ph], w);
    for (int i = 0; i < lay.slots; ++i) x(lay.Index(ph, i)) = (s[i] * rot).real();
  }
  return x;
}

Phasor ZohFundamental(Phasor u, double w, double ts) {
  const double x = 0.5 * w * ts;
  const double sinc = x == 0.0 ? 1.0 : std::sin(x) / x;
  return u * sinc * std::polar(1.0, -x);
}

}  // namespace svoc::plant
