#include "plant_hil/model/network_exact_stepper.hpp"

#include <unsupported/Eigen/MatrixFunctions>

namespace svoc::plant {

namespace {
constexpr int kMaxAug = kMaxSlots + kMaxBranches + 2;
using AugMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxAug, kMaxAug>;
}  // namespace

NetworkExactStepper::NetworkExactStepper(const NetworkParams& p, const GridEmulator& grid)
    : NetworkStepper(p, grid),
      patterns_(std::size_t{1} << p.n_branches),
      cache_(static_cast<std::size_t>(kPhases) * patterns_) {
  for (int ph = 0; ph < kPhases; ++ph) OnTopologyChanged(ph);
}

void NetworkExactStepper::OnTopologyChanged(int phase) noexcept {
  for (unsigned m = 0; m < patterns_; ++m) Entry(phase, m).valid = false;
  Discretise(phase, 0U, &Entry(phase, 0U));
}

const NetworkExactStepper::PhaseDiscrete& NetworkExactStepper::discrete(int phase,
                                                                        unsigned mask) noexcept {
  PhaseDiscrete& d = Entry(phase, mask);
  if (!d.valid) Discretise(phase, mask, &d);
  return d;
}

void NetworkExactStepper::Discretise(int phase, unsigned mask, PhaseDiscrete* out) noexcept {
  PhaseSystem sys;
  model_.BuildPhaseSystem(phase, mask, &sys);
  const int n = model_.ActiveSlots(phase, &out->slot);
  const int nb = model_.params().n_branches;
  const double ts = model_.params().ts_s;
  // Columns: active states, one per leg, e, and e's slope (e(t) = e_k + (t/Ts)(e_k+1 - e_k)).
  AugMatrix m = AugMatrix::Zero(n + nb + 2, n + nb + 2);
  for (int i = 0; i < n; ++i) {
    const int si = out->slot[i];
    for (int j = 0; j < n; ++j) m(i, j) = sys.a(si, out->slot[j]);
    for (int k = 0; k < nb; ++k) m(i, n + k) = sys.bu(si, k);
    m(i, n + nb) = sys.be(si);
  }
  m(n + nb, n + nb + 1) = 1.0 / ts;
  const AugMatrix e = (m * ts).exp();
  out->n = n;
  out->ad = e.topLeftCorner(n, n);
  out->bd = e.block(0, n, n, nb);
  out->g0 = e.block(0, n + nb, n, 1);
  out->g1 = e.block(0, n + nb + 1, n, 1);
  out->valid = true;
  ++discretisations_;
}

StepStatus NetworkExactStepper::Advance(const NetworkDrive& drive, double t0, double t1,
                                        NetworkState* x1s) noexcept {
  const int nb = model_.params().n_branches;
  *x1s = x_;  // held slots keep their value
  for (int ph = 0; ph < kPhases; ++ph) {
    unsigned mask = 0;
    std::array<double, kMaxBranches> u{};
    for (int k = 0; k < nb; ++k) {
      const bool blocked = drive[k].mode[ph] == LegMode::kBlocked;
      mask |= (blocked ? 1U : 0U) << k;
      u[k] = blocked ? 0.0 : drive[k].u_v[ph];
    }
    const PhaseDiscrete& d = discrete(ph, mask);
    const double e0 = grid_->Voltage(ph, t0), e1 = grid_->Voltage(ph, t1);
    const double de = e1 - e0;
    const double* x = Block(x_, ph);
    double* y = Block(x1s, ph);
    // Summation order as Eigen's fixed-size ad * x + bd0 * u + g0 * e0 + g1 * (e1 - e0) in
    // ExactPlantStepper: the single-inverter case is bit-identical.
    for (int i = 0; i < d.n; ++i) {
      double s = d.ad(i, 0) * x[d.slot[0]];
      for (int j = 1; j < d.n; ++j) s += d.ad(i, j) * x[d.slot[j]];
      for (int k = 0; k < nb; ++k) s = s + d.bd(i, k) * u[k];
      s = s + d.g0(i) * e0;
      s = s + d.g1(i) * de;
      y[d.slot[i]] = s;
    }
  }
  return StepStatus::kOk;
}

}  // namespace svoc::plant
