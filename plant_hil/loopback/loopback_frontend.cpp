#include "plant_hil/loopback/loopback_frontend.hpp"

#include "rt_app/runtime/cyclic_runner.hpp"

namespace svoc::io {

LoopbackFrontEnd::LoopbackFrontEnd(const plant::PlantParams& pp, double ts_s) : ts_s_(ts_s) {
  plant::PlantSolverOptions so;
  so.kind = plant::PlantSolverKind::kExact;
  plant_ = std::make_unique<plant::Plant>(pp, so);
  plant_->grid().ResetToNominal(0.0);
  plant_->Reset(plant::StateVector::Zero(), 0.0);
}

bool LoopbackFrontEnd::Open(std::string*) { return true; }

bool LoopbackFrontEnd::Read(Measurement* m) noexcept {
  if (!fresh_) return false;
  fresh_ = false;
  const plant::PlantMeasurements pm = plant_->Measure();
  m->sample = k_;
  m->t_s = static_cast<double>(k_) * ts_s_;
  m->values() = pm.values();
  m->board_status = 0;
  m->rx_time_ns = rt::MonotonicNs();
  ++stats_.rx;
  return true;
}

bool LoopbackFrontEnd::Write(const Command& c) noexcept {
  if (c.sample != k_) return true;  // a re-sent command: the step is already taken
  ++stats_.tx;
  if (plant_->Step({c.v_inv_ref_v, c.gates_enabled}) != plant::StepStatus::kOk) {
    ++stats_.tx_dropped;
    return false;
  }
  ++k_;
  fresh_ = true;
  return true;
}

bool LoopbackFrontEnd::WaitReadable(std::int64_t) noexcept { return fresh_; }

}  // namespace svoc::io
