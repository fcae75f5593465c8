#include "plant_hil/playback/microgrid_player.hpp"

#include <cmath>
#include <stdexcept>

#include "plant_hil/model/network_model.hpp"
#include "rt_app/config/config_reader.hpp"

namespace svoc::sim {
namespace {

plant::LoadParams ToPlant(const PhaseLoad& l) { return {l.enabled, l.r_ohm, l.l_h}; }

}  // namespace

plant::NetworkParams MicrogridNetwork(const Scenario& sc, const plant::PlantConfig& pc) {
  const MicrogridSpec& mg = sc.microgrid;
  plant::NetworkParams n = pc.network;
  const plant::BranchParams tmpl = n.branch[0];
  n.n_branches = static_cast<int>(mg.inverters.size());
  for (int k = 0; k < n.n_branches; ++k) {
    plant::BranchParams b = tmpl;
    b.rating_va = mg.inverters[k].rating_va;
    b.line_r_ohm = mg.inverters[k].line_r_ohm;
    b.line_l_h = mg.inverters[k].line_l_h;
    n.branch[k] = b;
  }
  n.bus_c_f += mg.bus_c_f;
  n.load[0].phase = WithScenarioLoad(sc, pc.params).load;
  n.n_loads = 1 + static_cast<int>(mg.extra_loads.size());
  for (std::size_t j = 0; j < mg.extra_loads.size(); ++j)
    for (int x = 0; x < 3; ++x) n.load[j + 1].phase[x] = ToPlant(mg.extra_loads[j][x]);
  n.breaker_closed = mg.breaker_closed;
  try {
    plant::CheckNetworkParams(n);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(sc.file + ": [microgrid]: the plant refuses this network: " + e.what());
  }
  return n;
}

MicrogridScenarioPlant::MicrogridScenarioPlant(const Scenario& sc, const plant::PlantConfig& pc,
                                               plant::PlantSolverKind solver, double preroll_s)
    : sc_(sc), grid_(sc), sync_(sc.microgrid.sync, pc.params.ts_s, pc.params.grid_hz, pc.params.grid_v_rms),
      ts_(pc.params.ts_s) {
  plant::PlantSolverOptions so = pc.solver;
  so.kind = solver;
  try {
    plant_ = std::make_unique<plant::MicrogridPlant>(MicrogridNetwork(sc, pc), so);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(sc.file + ": [microgrid]: the plant refuses this network: " + e.what());
  }
  const double t0 = -preroll_s;
  plant_->grid().ResetToNominal(t0);
  plant_->Reset(t0);
  plant::NetworkInputs off{};
  for (auto& b : off.branch) b = plant::PlantInputs{{0.0, 0.0, 0.0}, false};  // every branch's gates off
  const long n_pre = std::lround(preroll_s / ts_);
  for (long k = 0; k < n_pre; ++k) plant_->Step(off);
}

void MicrogridScenarioPlant::ApplyBreaker(const BreakerEvent& e, double t) {
  BreakerRecord r;
  r.t_s = e.t_s;
  r.action = e.action;
  r.t_done_s = t;
  if (by_operator_ && e.action != BreakerAction::kClose) {
    CancelOperatorReconnect(std::string("cancelled: the scenario's ") + (e.action == BreakerAction::kOpen ? "open" : "reconnect") +
                            " event at t = " + std::to_string(t) + " s");
  }
  if (e.action == BreakerAction::kOpen) {
    armed_ = false;  // an open cancels a pending reconnection
    const bool changed = plant_->OpenBreaker(e.forced ? plant::Interrupt::kForced : plant::Interrupt::kAtCurrentZero);
    r.outcome = changed ? "opened" : "unchanged";
  } else if (e.action == BreakerAction::kClose) {
    r.sync = sync_.reading();  // the reading of the sample before
    r.detail = "unsupervised close; " + sync_.Describe();
    r.outcome = plant_->CloseBreaker() ? "closed" : "unchanged";
  } else {
    r.expect_closed = e.expect_closed;
    if (plant_->BreakerClosed()) {
      r.outcome = "unchanged";
      r.ok = e.expect_closed;
    } else {
      armed_ = true;
      armed_resync_ = e.resync;
      armed_deadline_ = t + e.timeout_s;
      in_window_since_ = -1.0;
      armed_record_ = records_.size();
      r.outcome = "pending";
    }
  }
  records_.push_back(r);
}

bool MicrogridScenarioPlant::RequestReconnect() {
  if (armed_ || plant_->BreakerClosed()) return false;
  armed_ = armed_resync_ = by_operator_ = true;
  armed_deadline_ = static_cast<double>(k_) * ts_ + sc_.microgrid.sync.operator_timeout_s;
  in_window_since_ = -1.0;
  operator_outcome_.reset();
  return true;
}

void MicrogridScenarioPlant::CancelOperatorReconnect(const std::string& why) {
  if (!operator_pending()) return;
  operator_outcome_ = OperatorReconnectOutcome{false, why, sync_.reading()};
  armed_ = by_operator_ = false;
}

std::optional<OperatorReconnectOutcome> MicrogridScenarioPlant::TakeOperatorOutcome() {
  std::optional<OperatorReconnectOutcome> o;
  o.swap(operator_outcome_);
  return o;
}

void MicrogridScenarioPlant::UpdateRelay(const plant::NetworkMeasurements& m, double t) {
  sync_.Add(m.v_bus_v, m.v_grid_side_v);
  if (!armed_) return;
  if (sync_.InWindow()) {
    if (in_window_since_ < 0.0) in_window_since_ = t;
  } else {
    in_window_since_ = -1.0;
  }
  const bool close = in_window_since_ >= 0.0 && t - in_window_since_ >= sc_.microgrid.sync.hold_s - 1e-12;
  if (!close && t < armed_deadline_) return;
  if (by_operator_) {
    if (close) plant_->CloseBreaker();
    operator_outcome_ = OperatorReconnectOutcome{close, sync_.Describe(), sync_.reading()};
    armed_ = by_operator_ = false;
    return;
  }
  BreakerRecord& r = records_[armed_record_];
  r.t_done_s = t;
  r.sync = sync_.reading();
  r.detail = sync_.Describe();
  if (close) {
    plant_->CloseBreaker();
    r.outcome = "closed";
  } else {
    r.outcome = "refused";
  }
  r.ok = (r.outcome == "closed") == r.expect_closed;
  armed_ = false;
}

void MicrogridScenarioPlant::ApplyLoadStep(const LoadStepEvent& e, double t) {
  LoadStepRecord r;
  r.t_s = t;
  r.bank = e.bank;
  for (int x = 0; x < 3; ++x) {
    if (!e.phase[x]) continue;
    if (!plant_->SetLoad(e.bank, x, ToPlant(*e.phase[x]))) {
      r.applied = false;
      r.detail += std::string(r.detail.empty() ? "" : "; ") + "phase " + char('a' + x) + " refused by the plant";
    }
  }
  load_records_.push_back(r);
}

plant::NetworkMeasurements MicrogridScenarioPlant::Measure() {
  const double t = static_cast<double>(k_) * ts_;
  grid_.Apply(t, plant_->grid());
  const auto& mg = sc_.microgrid;
  while (next_load_ < mg.load_steps.size() && mg.load_steps[next_load_].t_s <= t + 1e-12)
    ApplyLoadStep(mg.load_steps[next_load_++], t);
  while (next_breaker_ < mg.breaker.size() && mg.breaker[next_breaker_].t_s <= t + 1e-12)
    ApplyBreaker(mg.breaker[next_breaker_++], t);
  plant::NetworkMeasurements m = plant_->Measure();
  UpdateRelay(m, t);
  if (m.breaker_closed != plant_->BreakerClosed()) m = plant_->Measure();  // the relay closed it
  m.sample = k_;
  m.t_s = t;
  for (int b = 0; b < m.n_branches; ++b) {
    m.branch[b].sample = k_;
    m.branch[b].t_s = t;
  }
  return m;
}

plant::StepStatus MicrogridScenarioPlant::Step(const plant::NetworkInputs& in) noexcept {
  const plant::StepStatus st = plant_->Step(in);
  if (st == plant::StepStatus::kOk) ++k_;
  return st;
}

}  // namespace svoc::sim
