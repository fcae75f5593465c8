// The N-branch plant as a microgrid scenario sees it (the counterpart of ScenarioPlant for
// MicrogridPlant): the scenario's inverters (rating, line), load banks and initial breaker state on
// top of the configured plant; a gates-off pre-roll before t = 0; then, as the samples come, the
// grid events (GridEventPlayer), the [[load_step]] events and the [[breaker]] events:
//   open       the breaker opens (each pole at its current zero, or forced);
//   close      it closes at once, whatever the voltages across it (an unsupervised close);
//   reconnect  a synchronism check (SyncCheck, the scenario's [microgrid.sync_check] windows) is armed:
//              the breaker closes at the first sample after the check has held for hold_s, or the
//              reconnection is refused with the check's reading once timeout_s has passed. While it is
//              armed with resync = true, resync_requested() asks the controllers to resynchronise.
// An operator's reconnection (RequestReconnect: svoc-fault reconnect through svoc-plant) is armed like a
// scenario's reconnect with resync = true and [microgrid.sync_check] operator_timeout_s; its outcome is
// taken once (TakeOperatorOutcome), not recorded among the scenario's events.
// Every event's outcome is recorded (records()). Measurements carry the scenario's sample counter and
// time (k, k * Ts). NOT real-time safe (records and messages allocate).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "plant_hil/model/plant_config.hpp"
#include "plant_hil/playback/scenario_player.hpp"
#include "plant_hil/solver/microgrid.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "plant_hil/playback/sync_check.hpp"

namespace svoc::sim {

struct BreakerRecord {
  double t_s = 0.0;          // the event's time
  BreakerAction action = BreakerAction::kOpen;
  std::string outcome;       // "opened", "closed", "refused", "unchanged" (already in that state)
  double t_done_s = 0.0;     // when the breaker was commanded (or the reconnection refused)
  std::string detail;        // the sync check's reading at the decision (reconnect)
  SyncReading sync;          // ditto, as numbers
  bool expect_closed = true; // reconnect only
  bool ok = true;            // the outcome the scenario expects
};

struct LoadStepRecord {
  double t_s = 0.0;
  int bank = 0;
  bool applied = true;
  std::string detail;
};

// The scenario's network: n branches as the configured branch 1 with the scenario's ratings and lines,
// bank 1 = the scenario's [load] (or the configured one), banks 2.. = [[microgrid.load]], the breaker's
// initial state. Throws config::ConfigError if the plant refuses the network (naming the reason).
plant::NetworkParams MicrogridNetwork(const Scenario& sc, const plant::PlantConfig& pc);

struct OperatorReconnectOutcome {
  bool closed = false;
  std::string detail;  // the sync check's reading at the decision, or why it was cancelled
  SyncReading sync;
};

class MicrogridScenarioPlant {
 public:
  MicrogridScenarioPlant(const Scenario& sc, const plant::PlantConfig& pc, plant::PlantSolverKind solver,
                         double preroll_s = 0.3);
  // Applies the events due at the present sample, then returns its measurement.
  plant::NetworkMeasurements Measure();
  plant::StepStatus Step(const plant::NetworkInputs& in) noexcept;
  std::uint64_t sample() const noexcept { return k_; }
  bool resync_requested() const noexcept { return armed_ && armed_resync_; }
  // Arms an operator's reconnection from the next measurement on; false (nothing armed) while the
  // breaker is closed or a reconnection is already armed.
  bool RequestReconnect();
  // Ends a pending operator reconnection as refused (e.g. the operator opened the breaker).
  void CancelOperatorReconnect(const std::string& why);
  bool operator_pending() const noexcept { return armed_ && by_operator_; }
  // The operator's reconnection once decided (closed, or refused with the reading); then empty again.
  std::optional<OperatorReconnectOutcome> TakeOperatorOutcome();
  const std::vector<BreakerRecord>& records() const { return records_; }
  const std::vector<LoadStepRecord>& load_records() const { return load_records_; }
  plant::MicrogridPlant& plant() noexcept { return *plant_; }
  const SyncCheck& sync_check() const { return sync_; }

 private:
  void ApplyBreaker(const BreakerEvent& e, double t);
  void ApplyLoadStep(const LoadStepEvent& e, double t);
  void UpdateRelay(const plant::NetworkMeasurements& m, double t);

  const Scenario& sc_;
  std::unique_ptr<plant::MicrogridPlant> plant_;
  GridEventPlayer grid_;
  SyncCheck sync_;
  double ts_;
  std::uint64_t k_ = 0;
  std::size_t next_breaker_ = 0, next_load_ = 0;
  bool armed_ = false, armed_resync_ = false, by_operator_ = false;
  std::optional<OperatorReconnectOutcome> operator_outcome_;
  double armed_deadline_ = 0.0, in_window_since_ = -1.0;
  std::size_t armed_record_ = 0;
  std::vector<BreakerRecord> records_;
  std::vector<LoadStepRecord> load_records_;
};

}  // namespace svoc::sim
