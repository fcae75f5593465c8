#include "plant_hil/model/network_stepper.hpp"

#include <cmath>

#include "plant_hil/model/plant_model.hpp"

namespace svoc::plant {

NetworkStepper::NetworkStepper(const NetworkParams& p, const GridEmulator& grid)
    : model_(p), grid_(&grid), x_(NetworkState::Zero(model_.layout().states())) {}

bool NetworkStepper::Finite(const NetworkInputs& in) const noexcept {
  for (int k = 0; k < model_.params().n_branches; ++k) {
    for (double u : in.branch[k].u_inv_v) {
      if (!std::isfinite(u)) return false;
    }
  }
  return true;
}

StepStatus NetworkStepper::Step(const NetworkInputs& in) noexcept {
  if (!Finite(in)) return StepStatus::kBadInput;
  const double t0 = TimeOf(sample_), t1 = TimeOf(sample_ + 1);
  const NetworkDrive d = ResolveNetworkDrive(model_, in, x_);
  NetworkState x1(x_.size());
  const StepStatus st = Advance(d, t0, t1, &x1);
  if (st != StepStatus::kOk) return st;
  const NetworkLayout& lay = model_.layout();
  for (int k = 0; k < lay.n_branches; ++k) {
    for (int ph = 0; ph < kPhases; ++ph) CommutateLeg(d[k].mode[ph], &x1(lay.Index(ph, lay.i_f[k])));
  }
  HoldInactiveSlots(t1, &x1);
  if (!x1.allFinite()) return StepStatus::kNonFinite;
  const unsigned changed = FinishInterruptions(x_, &x1);
  x_ = x1;
  drive_ = d;
  ++sample_;
  for (int ph = 0; ph < kPhases; ++ph) {
    if (((changed >> ph) & 1U) != 0U) Changed(ph);
  }
  return StepStatus::kOk;
}

void NetworkStepper::HoldInactiveSlots(double t1, NetworkState* x1) const noexcept {
  const NetworkLayout& lay = model_.layout();
  for (int ph = 0; ph < kPhases; ++ph) {
    double* x = Block(x1, ph);
    if (model_.pole_conducts(ph)) {
      x[lay.v_g] = x[lay.v_bus];  // one node
    } else if (!model_.grid_node_live(ph)) {
      x[lay.i_g] = 0.0;  // no grid-side capacitance: no current
      x[lay.v_g] = grid_->Voltage(ph, t1);
    }
  }
}

unsigned NetworkStepper::FinishInterruptions(const NetworkState& x0s, NetworkState* x1s) noexcept {
  const NetworkLayout& lay = model_.layout();
  unsigned changed = 0;
  for (int ph = 0; ph < kPhases; ++ph) {
    const double* x0 = Block(x0s, ph);
    double* x1 = Block(x1s, ph);
    if (model_.breaker(ph) == PoleState::kOpening &&
        model_.BreakerCurrent(ph, x0) * model_.BreakerCurrent(ph, x1) <= 0.0) {
      OpenPole(ph, x1);
      changed |= 1U << ph;
    }
    for (int j = 0; j < lay.n_loads; ++j) {
      if (!model_.load_opening(j, ph)) continue;
      double& i = x1[lay.i_load[j]];
      if (x0[lay.i_load[j]] * i > 0.0) continue;
      LoadParams l = model_.load(j, ph);
      switching_loss_j_ += 0.5 * l.l_h * i * i;
      i = 0.0;
      l.enabled = false;
      model_.set_load(j, ph, l);
      model_.set_load_opening(j, ph, false);
      changed |= 1U << ph;
    }
  }
  return changed;
}

void NetworkStepper::OpenPole(int ph, double* x) noexcept {
  const NetworkLayout& lay = model_.layout();
  model_.set_breaker(ph, PoleState::kOpen);
  x[lay.v_g] = x[lay.v_bus];
  if (model_.params().grid.cg_f == 0.0) {
    switching_loss_j_ += 0.5 * model_.params().grid.lg_h * x[lay.i_g] * x[lay.i_g];
    x[lay.i_g] = 0.0;
  }
}

void NetworkStepper::ClosePole(int ph, double* x) noexcept {
  const NetworkLayout& lay = model_.layout();
  const double c1 = model_.c_bus_open_f(), c2 = model_.params().grid.cg_f;
  if (c2 > 0.0) {
    const double dv = x[lay.v_bus] - x[lay.v_g];
    const double v = (c1 * x[lay.v_bus] + c2 * x[lay.v_g]) / (c1 + c2);
    switching_loss_j_ += 0.5 * c1 * c2 / (c1 + c2) * dv * dv;
    x[lay.v_bus] = v;
  }
  x[lay.v_g] = x[lay.v_bus];
  model_.set_breaker(ph, PoleState::kClosed);
}

void NetworkStepper::Changed(int phase) noexcept {
  ++topology_changes_;
  OnTopologyChanged(phase);
}

bool NetworkStepper::Reset(const NetworkState& x0, double t0_s) noexcept {
  if (x0.size() != x_.size()) return false;
  x_ = x0;
  t0_s_ = t0_s;
  sample_ = 0;
  drive_ = NetworkDrive{};
  switching_loss_j_ = 0.0;
  return true;
}

void NetworkStepper::RestoreInitialTopology() noexcept {
  model_.RestoreInitialTopology();
  for (int ph = 0; ph < kPhases; ++ph) Changed(ph);
}

bool NetworkStepper::OpenBreaker(Interrupt how) noexcept {
  bool any = false;
  for (int ph = 0; ph < kPhases; ++ph) {
    const PoleState s = model_.breaker(ph);
    if (s == PoleState::kOpen) continue;
    double* x = Block(&x_, ph);
    if (how == Interrupt::kForced || model_.BreakerCurrent(ph, x) == 0.0) {
      OpenPole(ph, x);
      Changed(ph);
      any = true;
    } else if (s == PoleState::kClosed) {
      model_.set_breaker(ph, PoleState::kOpening);
      any = true;
    }
  }
  return any;
}

bool NetworkStepper::CloseBreaker() noexcept {
  bool any = false;
  for (int ph = 0; ph < kPhases; ++ph) {
    const PoleState s = model_.breaker(ph);
    if (s == PoleState::kClosed) continue;
    any = true;
    if (s == PoleState::kOpening) {
      model_.set_breaker(ph, PoleState::kClosed);  // still conducting: nothing else changes
      continue;
    }
    ClosePole(ph, Block(&x_, ph));
    Changed(ph);
  }
  return any;
}

bool NetworkStepper::AcceptsLoad(int j, int ph, const LoadParams& l) const noexcept {
  if (j < 0 || j >= model_.layout().n_loads || ph < 0 || ph >= kPhases || !LoadValueValid(l)) {
    return false;
  }
  return !l.enabled || Integrable(l);
}

bool NetworkStepper::SetLoad(int j, int ph, const LoadParams& l, Interrupt how) noexcept {
  const NetworkLayout& lay = model_.layout();
  if (!AcceptsLoad(j, ph, l)) return false;
  const LoadParams now = model_.load(j, ph);
  double& i = Block(&x_, ph)[lay.i_load[j]];
  if (l.enabled) {
    if (now.enabled && !model_.load_opening(j, ph) && now.r_ohm == l.r_ohm && now.l_h == l.l_h) {
      return true;  // no change
    }
    // Current continuous through the step; the change in its stored energy is booked.
    if (now.enabled) switching_loss_j_ += 0.5 * (now.l_h - l.l_h) * i * i;
    if (!now.enabled) i = 0.0;
    model_.set_load(j, ph, l);
    model_.set_load_opening(j, ph, false);
    Changed(ph);
    return true;
  }
  if (!now.enabled) {
    model_.set_load(j, ph, l);
    return true;
  }
  if (how == Interrupt::kForced || i == 0.0) {
    switching_loss_j_ += 0.5 * now.l_h * i * i;
    i = 0.0;
    model_.set_load(j, ph, LoadParams{false, now.r_ohm, now.l_h});
    model_.set_load_opening(j, ph, false);
    Changed(ph);
  } else {
    model_.set_load_opening(j, ph, true);
  }
  return true;
}

}  // namespace svoc::plant
