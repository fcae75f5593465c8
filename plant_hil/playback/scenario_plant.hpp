// The plant side of a scenario's playback: grid events applied sample by sample, so every wiring
// (in-process simulator, LCM HIL plant and controller processes, vcan HIL) applies the same events at
// the same samples: sample k is at t = k * Ts, and an event at t_e takes effect at the first sample
// with t >= t_e. The controller side (setpoint events) is rt_app/sim/setpoint_player.hpp.
// Depends on the scenario model and the plant only (no controller).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "plant_hil/model/plant_types.hpp"
#include "plant_hil/solver/plant.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {

// Grid events -> the grid emulator. Phase jumps are accumulated so that `clear` undoes them.
class GridEventPlayer {
 public:
  explicit GridEventPlayer(const Scenario& sc) : sc_(&sc) {}
  // Applies every event due at time t. Returns the number applied.
  int Apply(double t_s, plant::GridEmulator& grid) noexcept;

 private:
  const Scenario* sc_;
  std::size_t next_ = 0;
  std::array<double, 3> jumps_deg_{0, 0, 0};
};

// The plant as a scenario sees it: the scenario's load, a gates-off pre-roll before t = 0 (so the
// grid's LC transient has died out), then grid events applied as the samples come. Measurements
// carry the scenario's sample counter and time (k, k * Ts).
class ScenarioPlant {
 public:
  ScenarioPlant(const Scenario& sc, const plant::PlantParams& pp, plant::PlantSolverKind solver,
                double preroll_s = 0.3);
  // Applies the grid events due at the present sample, then returns its measurement.
  plant::PlantMeasurements Measure() noexcept;
  plant::StepStatus Step(const plant::PlantInputs& in) noexcept;
  std::uint64_t sample() const noexcept { return k_; }
  double ts_s() const noexcept { return ts_; }
  plant::Plant& plant() noexcept { return *plant_; }

 private:
  std::unique_ptr<plant::Plant> plant_;
  GridEventPlayer grid_;
  double ts_;
  std::uint64_t k_ = 0;
};

// The grid emulator's frequency as the scenario plays it (the truth a synchronisation criterion is
// judged against), for runs whose plant is elsewhere (a HIL log) and the in-process runner alike:
// its own GridEmulator driven by a GridEventPlayer, queried at increasing times.
class GridReference {
 public:
  GridReference(const Scenario& sc, double v_n_rms, double f_n_hz);
  // Mean of the three phases' frequencies at t (t must not decrease between calls). Recomputed only
  // while a ramp runs or when an event is due; constant in between.
  double FrequencyHz(double t_s) noexcept;

 private:
  const Scenario* sc_;
  plant::GridEmulator grid_;
  GridEventPlayer player_;
  std::size_t next_event_ = 0;
  double f_ = 0.0, valid_until_ = -1.0;
  bool ramping_ = true;
};

// The scenario's [plant] load overrides applied to a parameter set.
plant::PlantParams WithScenarioLoad(const Scenario& sc, plant::PlantParams pp);

}  // namespace svoc::sim
