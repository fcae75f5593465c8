#include "plant_hil/playback/scenario_plant.hpp"

#include <cmath>

namespace svoc::sim {

int GridEventPlayer::Apply(double t, plant::GridEmulator& g) noexcept {
  int n = 0;
  while (next_ < sc_->grid.size() && sc_->grid[next_].t_s <= t + 1e-12) {
    const GridEvent& e = sc_->grid[next_++];
    ++n;
    for (int x = 0; x < 3; ++x) {
      if (!e.phases[x]) continue;
      plant::GridTarget tg;
      tg.ramp_s = e.ramp_s;
      if (e.clear) {
        tg.amplitude_pu = 1.0;
        tg.frequency_hz = g.nominal_hz();
        if (jumps_deg_[x] != 0.0) tg.phase_jump_deg = -jumps_deg_[x];
        jumps_deg_[x] = 0.0;
      } else {
        tg.amplitude_pu = e.residual_pu;
        tg.frequency_hz = e.frequency_hz;
        tg.phase_jump_deg = e.phase_jump_deg;
        if (e.phase_jump_deg) jumps_deg_[x] += *e.phase_jump_deg;
      }
      g.Set(x, tg, t);
    }
  }
  return n;
}

GridReference::GridReference(const Scenario& sc, double v_n_rms, double f_n_hz)
    : sc_(&sc), grid_(v_n_rms, f_n_hz), player_(sc) {
  grid_.ResetToNominal(0.0);
}

double GridReference::FrequencyHz(double t) noexcept {
  if (!ramping_ && t < valid_until_) return f_;
  player_.Apply(t, grid_);
  while (next_event_ < sc_->grid.size() && sc_->grid[next_event_].t_s <= t + 1e-12) ++next_event_;
  valid_until_ = next_event_ < sc_->grid.size() ? sc_->grid[next_event_].t_s - 1e-12 : 1e300;
  f_ = 0.0;
  ramping_ = false;
  for (int x = 0; x < 3; ++x) {
    const plant::GridPhaseStatus st = grid_.Status(x, t);
    f_ += st.frequency_hz / 3.0;
    ramping_ = ramping_ || st.ramping;
  }
  return f_;
}

plant::PlantParams WithScenarioLoad(const Scenario& sc, plant::PlantParams pp) {
  if (sc.load.override_config) {
    for (auto& l : pp.load) {
      l.enabled = sc.load.enabled;
      if (sc.load.enabled) {
        l.r_ohm = sc.load.r_ohm;
        l.l_h = sc.load.l_h;
      }
    }
  }
  return pp;
}

ScenarioPlant::ScenarioPlant(const Scenario& sc, const plant::PlantParams& pp,
                             plant::PlantSolverKind solver, double preroll_s)
    : grid_(sc), ts_(pp.ts_s) {
  plant::PlantSolverOptions so;
  so.kind = solver;
  plant_ = std::make_unique<plant::Plant>(WithScenarioLoad(sc, pp), so);
  const double t0 = -preroll_s;
  plant_->grid().ResetToNominal(t0);
  plant_->Reset(plant::StateVector::Zero(), t0);
  const plant::PlantInputs off{{0.0, 0.0, 0.0}, false};
  const long n_pre = std::lround(preroll_s / ts_);
  for (long k = 0; k < n_pre; ++k) plant_->Step(off);
}

plant::PlantMeasurements ScenarioPlant::Measure() noexcept {
  const double t = static_cast<double>(k_) * ts_;
  grid_.Apply(t, plant_->grid());
  plant::PlantMeasurements m = plant_->Measure();
  m.sample = k_;
  m.t_s = t;
  return m;
}

plant::StepStatus ScenarioPlant::Step(const plant::PlantInputs& in) noexcept {
  const plant::StepStatus st = plant_->Step(in);
  if (st == plant::StepStatus::kOk) ++k_;
  return st;
}

}  // namespace svoc::sim
