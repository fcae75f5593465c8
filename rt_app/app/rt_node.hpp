// svoc-rt's wiring: the controller, the cyclic runner on its RT thread, a front end, and a non-RT
// service thread that does all LCM on the OPS bus (telemetry, status/heartbeat, run-time setpoints).
// The parts, each with one job: the RT thread runs the ControlCycle (control_cycle.hpp), whose
// StreamSupervisor (stream_supervisor.hpp) holds the process safety logic (sessions, watchdog,
// restarts, repeats, board trips, resets); the service thread runs the OpsBridge (ops_bridge.hpp);
// between them NodeShared (node_shared.hpp). Time comes from the node's cycle clock, which a test
// may inject (RtNodeOptions::clock).
//
//   front end --Read--> [RT thread: setpoint events, Controller::Step, safe-state override]
//                            --Write--> front end
//                            --SPSC--> telemetry queue --> service thread --> SVOC_TELEM(_FULL)
//   SVOC_SETPOINT --> service thread (HMAC check) --SPSC--> RT thread: Controller::SetSetpoint --SPSC--> ack
//
// The RT thread never calls LCM, never allocates, never blocks except in the clock's wait.
// Lock-step protocol: each measurement k is answered by exactly one controller step and command k;
// a retransmitted measurement (sample <= the last one stepped) is answered by re-sending the last
// command WITHOUT stepping, so the run stays deterministic when a packet is lost.
// Wall clock: one step per period on the newest measurement; a period without a fresh measurement
// re-sends the last command and counts a stall.
// NOT real-time safe: construction, Start(), Run() (which spawns/joins the RT thread).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "io_drivers/frontend.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "rt_app/app/log_writer.hpp"
#include "rt_app/app/stream_supervisor.hpp"
#include "rt_app/control/controller.hpp"
#include "rt_app/param_table/hil_config.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/security/auth_config.hpp"
#include "rt_app/security/run_end.hpp"

namespace svoc::app {

struct RtNodeOptions {
  control::ControllerKind kind = control::ControllerKind::kSvoc;
  control::ControllerParams cp;
  RtConfig rt;
  std::string ops_url;                 // empty: no ops bus (no telemetry, status or setpoints)
  // The front end is the LCM plant (svoc-plant): its signed status on the ops bus may end the run
  // (run_end.hpp). False (board link, loopback): SVOC_STATUS_PLANT is not even received.
  bool plant_status = false;
  const sim::Scenario* scenario = nullptr;  // initial setpoint + setpoint events by sample
  // One inverter of a microgrid run (svoc-rt --inverter): its own channels, its setpoint at t = 0
  // (instead of the scenario's [initial]), its start (gates off and the controller not stepped
  // before this sample, as in the in-process run), and the plant's breaker / resync signals in
  // measurement_t.board_status passed to the controller.
  io::lcm_channels::InverterChannels channels;
  std::optional<PowerSetpoint> initial;
  std::uint64_t start_sample = 0;
  bool microgrid = false;
  std::uint64_t stop_after_samples = 0;     // stop after this many samples (0: at the plant's end of run / signal)
  std::string log_path;                // non-empty: also write SVOC_TELEM_FULL batches and status to
                                       // this LCM log file (lossless: no UDP; lcm-logplayer replays it)
  bool hardware = false;               // the front end drives real hardware (refuse if degraded)
  bool quiet = false;
  // Command authentication of SVOC_SETPOINT on the ops bus (docs/HIL.md "Security"): with
  // auth.require_auth, Start() fails without auth.key (unless the ops bus is memq:// or absent).
  security::AuthSetup auth;
  // Called on the RT thread once it is set up (SCHED_FIFO, affinity, stack), before the loop starts,
  // with the run's degradation flags (runtime/process_setup.hpp): the start line says what it got.
  std::function<void(std::uint32_t degraded)> on_started;
  // Test hooks, called on the RT thread right before / after the cyclic loop.
  std::function<void()> on_rt_start, on_rt_end;
  // The cycle clock and time source (not owned; must outlive the node). Null: the real one that
  // rt.clock names (WallClock at rt.period_ns, or LockStepClock on the front end).
  rt::CycleClock* clock = nullptr;
};

// The supervisor's settings from the [rt] table.
StreamSupervisorConfig SupervisorConfig(const RtConfig& rt, bool lock_step);
struct NodeSnapshot;

struct RtSummary {
  std::uint64_t cycles = 0, samples = 0, duplicates = 0, stalls = 0, overruns = 0;
  std::uint64_t telemetry_dropped = 0, setpoints_accepted = 0, setpoints_rejected = 0;
  security::AuthCounts auth;  // commands (setpoints) by authentication result
  io::FrontEndStats fe;
  double wall_s = 0.0, steps_per_s = 0.0, realtime_factor = 0.0;
  std::uint32_t degraded = 0;
  bool tripped = false;                 // the overrun policy tripped
  control::TripInfo trip{};             // the controller's latched trip at the end (none: not tripped)
  std::uint64_t resets = 0, meas_timeouts = 0, sessions = 0;
  bool logging = false;                 // --log was given
  LogWriterStats log{};
  rt::RunExit exit = rt::RunExit::kStopped;
  std::uint64_t meas_rejected = 0;      // measurements too far ahead of the stream: never stepped
  std::uint64_t fragments_dropped = 0;  // LCM fragments dropped unread (control + ops bus)
  StopCause stop = StopCause::kNone;    // why the run ended
  int stop_signal = 0;
  std::string stop_detail;              // e.g. the peer's announcement
  std::string DescribeStop() const;     // the "run ended:" text
};

class RtNode {
 public:
  RtNode(RtNodeOptions o, io::FrontEnd& fe);
  ~RtNode();
  // Process setup (mlockall, heap pre-fault), controller, ops bus and service thread. False + error
  // if something essential failed (front end must already be open).
  bool Start(std::string* error);
  // Runs the RT thread to the end, then drains telemetry and publishes the final status.
  // Returns 0 ok, 1 failed (stalled / tripped / hardware refused).
  int Run();
  // Async-signal-safe. The first cause given is the one reported (returns true for it).
  bool RequestStop(StopCause cause = StopCause::kSignal, int signal = 0) noexcept {
    std::int8_t none = 0;
    const bool first = stop_cause_.compare_exchange_strong(none, static_cast<std::int8_t>(cause));
    if (first) stop_signal_.store(signal);
    stop_.store(true);
    return first;
  }
  const rt::CyclicRunner& runner() const { return *runner_; }
  const RtSummary& summary() const { return summary_; }
  std::uint32_t degraded() const { return degraded_.load(); }
  // The controller's telemetry (trip cause, bad / lost sample counters). Only after Run() returned.
  const control::Telemetry& controller_telemetry() const;

 private:
  struct Impl;
  bool OpenOpsBus(std::string* error);
  rt::RunExit RunRtThread();
  void SettleStopCause(rt::RunExit exit, bool reached_end) noexcept;
  void FillSummary(rt::RunExit exit, double wall);
  NodeSnapshot Snapshot() const;  // the counters now (any thread, after Start)
  RtNodeOptions opt_;
  io::FrontEnd* fe_;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<rt::CycleClock> own_clock_;
  rt::CycleClock* clock_ = nullptr;
  std::unique_ptr<rt::CyclicRunner> runner_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int8_t> stop_cause_{0};
  std::atomic<int> stop_signal_{0};
  std::atomic<std::uint32_t> degraded_{0};
  RtSummary summary_;
};

}  // namespace svoc::app
