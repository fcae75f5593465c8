// svoc-plant's wiring: the scenario's virtual plant (sim::ScenarioPlant: its load, pre-roll and
// grid events applied by sample, exactly as in svoc-sim) as a process on the LCM control bus.
//
// Lock-step: publish measurement k on SVOC_MEAS; wait for the command answering k on SVOC_CMD;
// take one 50 us step with it; k += 1. If no answer comes within retransmit_ms, measurement k is
// published again (svoc-rt answers a repeat without stepping); after give_up_s it fails.
// Wall clock: every period_ns (rt::CyclicRunner), one step with the newest command (held), then
// publish; overruns skip the missed periods and are counted.
// Grid events also arrive over LCM (SVOC_GRID_EVENT, HMAC-checked, answered on SVOC_GRID_EVENT_ACK), applied at
// the first sample >= their at_sample (before the scenario's own events of that sample).
// Ends after `steps` samples with status_t state = finished on SVOC_STATUS_PLANT (ops bus); ends
// early (state failed) when svoc-rt announces the end of its run in a signed SVOC_STATUS_RT
// (security/run_end.hpp), on a signal, when svoc-rt stays silent for give_up_s, or when a step fails; it
// always says which (PlantSummary::DescribeStop, status_t.stop_cause). Its own status is signed.
// Received through the bounded LCM receive path (io_drivers/lcm/udpm_receiver.hpp); commands pass the
// board's checks first (command_guard.hpp: non-finite ones rejected, overcurrent trip).
// Single-threaded; NOT real-time safe as a whole (LCM publishes allocate); the plant step is.
#pragma once

#include "io_drivers/board/board_protocol.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "plant_hil/model/plant_types.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/security/auth_config.hpp"
#include "rt_app/security/run_end.hpp"

namespace svoc::rt {
class CycleClock;
}

namespace svoc::plant_app {

struct PlantNodeOptions {
  std::string control_url, ops_url;     // ops_url empty: no status messages
  bool lockstep = true;
  std::int64_t period_ns = 50000;
  // Wall clock: the cycle clock (not owned; must outlive the run). Null: rt::WallClock at period_ns.
  // A test gives a fake one to run the loop's deadline and overrun accounting on fake time.
  rt::CycleClock* clock = nullptr;
  plant::PlantSolverKind solver = plant::PlantSolverKind::kArkode;
  std::uint64_t steps = 0;              // samples to run (0: the scenario's duration)
  std::int64_t retransmit_ms = 100;
  double give_up_s = 10.0;
  double preroll_s = 0.3;
  int cmd_miss_limit = board::kCmdMissLimit;  // wall clock: gates off after this many samples without a command
                                        // (the board's N_miss, docs/BOARD_PROTOCOL.md)
  int fifo_priority = 0;
  std::vector<int> cpus;
  bool quiet = false;
  // Authentication of SVOC_GRID_EVENT (docs/HIL.md "Security"): with auth.require_auth and no
  // auth.key the node does not start.
  security::AuthSetup auth;
  // A microgrid run (N >= 2): inverter k's key (index k - 1) for its channels (SVOC_STATUS_RT_k
  // checked, SVOC_STATUS_PLANT_k signed); absent or null: auth.key (svoc-plant --inverter-key k=FILE).
  std::vector<std::shared_ptr<const security::Key>> inverter_keys;
};

// The measurement-to-command latency as the plant sees it: from publishing measurement k (its first
// transmission) to receiving the command that answers k (its first copy), in 1 us bins. In
// lock-step one of these is a step's round trip; on the wall clock it is what svoc-rt adds to the
// loop, the transport both ways included.
struct CommandLatency {
  std::uint64_t count = 0;
  double p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
};

struct PlantSummary {
  std::uint64_t steps = 0, retransmits = 0, stale_commands = 0, decode_errors = 0;
  std::uint64_t grid_events_applied = 0, grid_events_rejected = 0;  // rejected: range checks (not auth)
  std::uint64_t cmd_timeouts = 0;       // wall clock: times the command watchdog disabled the gates
  std::uint64_t cmd_timeout_samples = 0;  // samples stepped with the gates off by the watchdog
  security::AuthCounts auth;  // grid events and svoc-rt's status by authentication result
  std::uint64_t commands_rejected = 0;  // non-finite reference / negative sample: never applied
  std::uint64_t oc_trips = 0;           // the plant's own overcurrent trip (the board's I_trip)
  std::uint64_t fragments_dropped = 0;  // LCM fragments dropped unread (control + ops bus)
  std::uint64_t publish_errors = 0;     // measurements sendto() refused (the peer sees a gap)
  double wall_s = 0.0;
  int inverters = 1;                    // svoc-rt processes served (a microgrid scenario: N)
  CommandLatency latency;
  // A microgrid run: the same per inverter (index k - 1), from measurement k published for that
  // inverter (its first transmission) to that inverter's command answering k (its first copy).
  std::vector<CommandLatency> inverter_latency;
  // Wall clock only (rt::CyclicRunner): steps that ended after the next deadline, the periods they
  // skipped, and the wake-up latency (wake time - deadline, cyclictest's measure).
  std::uint64_t overruns = 0, missed_deadlines = 0;
  CommandLatency wake_latency;
  std::uint32_t degraded = 0;
  bool ok = false;
  std::string error;
  app::StopCause stop = app::StopCause::kNone;  // why the run ended
  int stop_signal = 0;
  std::string DescribeStop() const;  // the "run ended:" text
};

// Runs to the end (or until *stop; *signal, if given, names the signal that set it). Throws
// config::ConfigError for an impossible scenario.
// The process and thread set-up both plant nodes run before opening their buses (memory lock and
// SCHED_FIFO when o.fifo_priority > 0, o.cpus): the rt::Degraded flags of what could not be had.
std::uint32_t SetupPlantProcess(const PlantNodeOptions& o);

PlantSummary RunPlantNode(const sim::Scenario& sc, const plant::PlantParams& pp, const PlantNodeOptions& o,
                          const std::atomic<bool>* stop = nullptr, const std::atomic<int>* signal = nullptr);

}  // namespace svoc::plant_app
