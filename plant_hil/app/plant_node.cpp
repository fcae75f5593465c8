#include "plant_hil/app/plant_node.hpp"

#include <pthread.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/measurement_t.hpp>
#include <svoc_lcm/status_t.hpp>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"
#include "plant_hil/app/command_guard.hpp"
#include "plant_hil/app/lock_step.hpp"
#include "plant_hil/app/plant_buses.hpp"
#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"
#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/security/auth.hpp"

namespace svoc::plant_app {
namespace ch = io::lcm_channels;

std::string PlantSummary::DescribeStop() const {
  switch (stop) {
    case app::StopCause::kEnd: return "the scenario's end (" + std::to_string(steps) + " samples)";
    case app::StopCause::kSignal: return "signal " + app::SignalName(stop_signal);
    case app::StopCause::kPeer:
    case app::StopCause::kPeerSilent:
    case app::StopCause::kFailed: return error;
    case app::StopCause::kNone: break;
  }
  return "unknown";
}

namespace {

// The plant as an LCM process: the buses, the handlers, the status, one run.
class PlantNode {
 public:
  PlantNode(const sim::Scenario& sc, const plant::PlantParams& pp, const PlantNodeOptions& o)
      : o_(o), plant_(sc, pp, o.solver, o.preroll_s), lcm_player_(lcm_sc_), guard_(board::kTripCurrentA),
        cmd_watchdog_(o.cmd_miss_limit), buses_(o) {
    ts_ = plant_.ts_s();
    n_ = o.steps ? o.steps : static_cast<std::uint64_t>(std::llround(sc.duration_s / ts_));
  }

  // The buses and the key; false with sum_.error if something is missing.
  bool Open();
  void Run(const std::atomic<bool>* stop, const std::atomic<int>* signal);
  PlantSummary& summary() { return sum_; }

 private:
  void OnCommand(const std::uint8_t* data, std::size_t size);
  void OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel);
  void OnRtStatus(const std::uint8_t* data, std::size_t size, std::string_view channel);
  void Pump(int timeout_ms) { buses_.Pump(timeout_ms); }
  void PublishMeasurement();
  void PublishStatus(std::int8_t state);
  plant::PlantInputs Inputs(const io::Command& c, bool gates);
  // Ends the run: why, the last status (3 times: udp), the wall time.
  void End(app::StopCause cause, const std::string& why);
  void RunLockStep(const std::atomic<bool>* stop);
  void RunWallClock(const std::atomic<bool>* stop);

  PlantNodeOptions o_;
  sim::ScenarioPlant plant_;
  sim::Scenario lcm_sc_;  // grid events received over LCM
  sim::GridEventPlayer lcm_player_;
  CommandGuard guard_;
  PlantCommandWatchdog cmd_watchdog_;  // wall clock
  double ts_ = 50e-6;
  std::uint64_t n_ = 0;
  PlantBuses buses_;  // the control and ops buses, the key (SVOC_MEAS through its sender)
  PlantSummary sum_;
  std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  // Lock-step: the sample whose command we wait for, and whether it came.
  std::uint64_t waiting_for_ = 0;
  bool have_cmd_ = false;
  io::Command cmd_{};  // newest accepted command (wall clock: any sample)
  std::uint64_t next_free_sample_ = 0;  // LCM events apply at >= this sample
  std::int64_t meas_seq_ = 0;
  io::Measurement meas_;
  // svoc-rt announced the end of its run (signed status), at its last answered sample.
  bool peer_ended_ = false;
  std::int64_t peer_sample_ = -1;
  std::string peer_why_;
  const std::atomic<int>* signal_ = nullptr;
  // Command latency: the first publication time of the last kStamps measurements, by sample.
  static constexpr std::size_t kStamps = 64;
  struct Stamp {
    std::int64_t sample = -1, ns = 0;
  };
  std::array<Stamp, kStamps> stamps_{};
  std::unique_ptr<rt::LatencyHistogram> latency_ = std::make_unique<rt::LatencyHistogram>();
};

bool PlantNode::Open() {
  if (!buses_.Open({}, &sum_.error)) return false;
  buses_.control_rx().Subscribe(ch::kCommand, [this](const std::uint8_t* d, std::size_t n, std::string_view) { OnCommand(d, n); });
  buses_.control_rx().Subscribe(ch::kGridEvent,
                                [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnGridEvent(d, n, c); });
  if (buses_.ops_rx()) {
    buses_.ops_rx()->Subscribe(ch::kStatusRt, [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnRtStatus(d, n, c); });
  }
  return true;
}

void PlantNode::OnCommand(const std::uint8_t* data, std::size_t size) {
  svoc_lcm::command_t m{};
  if (m.decode(data, 0, static_cast<int>(size)) < 0) {
    ++sum_.decode_errors;
    return;
  }
  io::Command c;
  if (!guard_.Accept(m, &c)) return;  // counted: the last good command stays in force
  Stamp& st = stamps_[static_cast<std::size_t>(m.sample) % kStamps];
  if (st.sample == m.sample) {
    latency_->Add(rt::MonotonicNs() - st.ns);
    st.sample = -1;  // a duplicate answer does not count twice
  }
  cmd_ = c;
  cmd_watchdog_.OnCommand(c.sample);
  if (c.sample == waiting_for_) {
    have_cmd_ = true;
  } else {
    ++sum_.stale_commands;  // answer to an older (retransmitted) measurement
  }
}

// SVOC_GRID_EVENT: verified, judged, scheduled and acked (PlantBuses::OnGridEvent); a breaker
// operation is refused: this plant has none.
void PlantNode::OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  buses_.OnGridEvent(data, size, channel, ts_, next_free_sample_, &lcm_sc_, &sum_,
                     [this](const svoc_lcm::grid_event_t& e, svoc_lcm::grid_event_ack_t& ack) {
                       ack.sample = -1;
                       ack.error = svoc_lcm::grid_event_ack_t::ERROR_NO_BREAKER;
                       ack.reason = "this plant has no grid breaker (a single-inverter scenario; a microgrid scenario has one)";
                       ++sum_.grid_events_rejected;
                       if (!o_.quiet) {
                         std::fprintf(stderr, "svoc-plant: grid event seq %lld rejected: %s\n", static_cast<long long>(e.seq),
                                      ack.reason.c_str());
                       }
                       buses_.PublishAck(ack);
                     });
  if (buses_.verifier()) sum_.auth = buses_.verifier()->counts();
}

// SVOC_STATUS_RT: svoc-rt's signed announcement of the end of its run ends this one (run_end.hpp).
void PlantNode::OnRtStatus(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  const app::PeerStatus p = buses_.JudgeRtStatus(buses_.verifier(), data, size, channel, &sum_);
  if (buses_.verifier()) sum_.auth = buses_.verifier()->counts();
  if (!p.Trusted()) return;
  if (p.Ended(svoc_lcm::status_t::ROLE_RT) && !peer_ended_) {
    peer_ended_ = true;
    peer_sample_ = p.st.sample;
    peer_why_ = p.Describe("svoc-rt");
  }
}

void PlantNode::PublishMeasurement() {
  const double t = static_cast<double>(plant_.sample()) * ts_;
  lcm_player_.Apply(t, plant_.plant().grid());
  const plant::PlantMeasurements pm = plant_.Measure();
  meas_.sample = pm.sample;
  meas_.t_s = pm.t_s;
  meas_.values() = pm.values();
  // The board's protections on this sample's currents (a latched overcurrent trip shows here).
  meas_.board_status = (meas_.board_status & board::status::kTripCmdTimeout) | guard_.BoardStatus(pm.i_inv_a);
  svoc_lcm::measurement_t mm{};
  io::ToLcm(meas_, meas_seq_++, &mm);
  Stamp& st = stamps_[static_cast<std::size_t>(pm.sample) % kStamps];
  if (st.sample != static_cast<std::int64_t>(pm.sample)) st = {static_cast<std::int64_t>(pm.sample), rt::MonotonicNs()};
  if (!buses_.meas_tx().Publish(ch::kMeasurement, mm)) ++sum_.publish_errors;
}

void PlantNode::PublishStatus(std::int8_t state) {
  if (!buses_.has_ops()) return;
  svoc_lcm::status_t st = buses_.Status(sum_, state, plant_.sample(), ts_);
  st.tx = meas_seq_;
  st.commands_rejected = static_cast<std::int64_t>(guard_.rejected());
  st.tripped = guard_.latched();
  buses_.PublishStatus(&st);
}

plant::PlantInputs PlantNode::Inputs(const io::Command& c, bool gates) {
  return plant::PlantInputs{c.v_inv_ref_v, guard_.Gate(gates && c.gates_enabled)};
}

void PlantNode::End(app::StopCause cause, const std::string& why) {
  sum_.stop = cause;
  if (cause == app::StopCause::kSignal && signal_) sum_.stop_signal = signal_->load();
  sum_.ok = cause == app::StopCause::kEnd;
  if (!sum_.ok) sum_.error = why;
  sum_.commands_rejected = guard_.rejected();
  sum_.oc_trips = guard_.trips();
  sum_.cmd_timeouts = cmd_watchdog_.timeouts();
  sum_.cmd_timeout_samples = cmd_watchdog_.timeout_samples();
  sum_.fragments_dropped = buses_.fragments_dropped();
  sum_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
  sum_.latency = Percentiles(*latency_);
  for (int i = 0; i < 3; ++i) PublishStatus(sum_.ok ? svoc_lcm::status_t::STATE_FINISHED : svoc_lcm::status_t::STATE_FAILED);  // end of run (repeated: udp)
}

void PlantNode::RunLockStep(const std::atomic<bool>* stop) {
  const std::int64_t give_up_ns = static_cast<std::int64_t>(o_.give_up_s * 1e9);
  const std::int64_t retransmit_ns = o_.retransmit_ms * 1'000'000;
  std::int64_t next_status_ns = rt::MonotonicNs();
  while (plant_.sample() < n_) {
    const std::uint64_t k = plant_.sample();
    waiting_for_ = k;
    have_cmd_ = false;
    next_free_sample_ = k + 1;
    PublishMeasurement();
    const std::int64_t waited_since = rt::MonotonicNs();
    std::int64_t resend_at = waited_since + retransmit_ns;
    while (!have_cmd_) {
      if (stop && stop->load()) return End(app::StopCause::kSignal, "");
      const std::int64_t now = rt::MonotonicNs();
      // svoc-rt announced its end: nothing more will answer sample k unless it already had (then the
      // command is on its way; give it one retransmission period).
      if (peer_ended_ && (peer_sample_ < static_cast<std::int64_t>(k) || now - waited_since > retransmit_ns)) {
        return End(app::StopCause::kPeer, peer_why_ + " before the scenario's end (sample " + std::to_string(k) + " of " +
                                              std::to_string(n_) + ")");
      }
      if (now >= resend_at) {
        if (now - waited_since > give_up_ns) {
          return End(app::StopCause::kPeerSilent, "svoc-rt did not answer sample " + std::to_string(k) + " for " +
                                                      std::to_string(o_.give_up_s) + " s");
        }
        ++sum_.retransmits;
        PublishMeasurement();  // same sample again (no events are due twice)
        resend_at = now + retransmit_ns;
      }
      Pump(static_cast<int>(std::clamp<std::int64_t>((resend_at - now) / 1'000'000, 1, 10)));
    }
    const std::string failed = StepLockStep(plant_, Inputs(cmd_, true), ts_, &sum_.steps, &next_status_ns,
                                            [this] { PublishStatus(svoc_lcm::status_t::STATE_RUNNING); });
    if (!failed.empty()) return End(app::StopCause::kFailed, failed);
  }
  End(app::StopCause::kEnd, "");
}

// On rt::CyclicRunner's absolute-deadline clock (the one svoc-rt runs on): one step per period with
// the newest command. A step that ends after the next deadline is an overrun: the missed periods are
// skipped (simulated time then lags the wall clock; no catch-up burst), counted and reported with the
// wake-up latency. The plant has no safe state of its own to trip to, so it never latches on overruns.
void PlantNode::RunWallClock(const std::atomic<bool>* stop) {
  rt::WallClock wall(o_.period_ns, stop);
  rt::RunnerOptions ro;
  ro.max_consecutive_overruns = std::numeric_limits<int>::max();
  rt::CycleClock& clock = o_.clock ? *o_.clock : wall;
  rt::CyclicRunner runner(clock, ro);
  std::int64_t next_status_ns = clock.NowNs();
  app::StopCause cause = app::StopCause::kSignal;
  PublishMeasurement();
  if (plant_.sample() >= n_) cause = app::StopCause::kEnd;
  const auto cycle = [&](rt::CycleContext& ctx) noexcept {
    if (peer_ended_) {
      cause = app::StopCause::kPeer;
      ctx.stop = true;
      return;
    }
    next_free_sample_ = plant_.sample() + 1;
    buses_.control_rx().Poll();
    if (buses_.ops_rx()) buses_.ops_rx()->Poll();
    // The command watchdog (command_guard.hpp): the command answering measurement k is due before
    // step k; measurement_t.board_status says CMD_TIMEOUT while it is missing.
    const bool fresh = cmd_watchdog_.Judge(plant_.sample());
    meas_.board_status = cmd_watchdog_.board_status();
    const plant::PlantInputs in = fresh ? Inputs(cmd_, true) : plant::PlantInputs{{0.0, 0.0, 0.0}, false};
    if (plant_.Step(in) != plant::StepStatus::kOk) {
      cause = app::StopCause::kFailed;
      ctx.stop = true;
      return;
    }
    ++sum_.steps;
    PublishMeasurement();
    if (plant_.sample() >= n_) {
      cause = app::StopCause::kEnd;
      ctx.stop = true;
    }
    if (ctx.wake_ns >= next_status_ns) {
      PublishStatus(svoc_lcm::status_t::STATE_RUNNING);
      next_status_ns = ctx.wake_ns + 100'000'000;
    }
  };
  if (cause != app::StopCause::kEnd) runner.Run(cycle);
  const rt::RunnerStats& rs = runner.stats();
  sum_.overruns = rs.overruns.load();
  sum_.missed_deadlines = rs.missed_deadlines.load();
  sum_.wake_latency = Percentiles(runner.latency());
  switch (cause) {
    case app::StopCause::kPeer: return End(cause, peer_why_ + " before the scenario's end");
    case app::StopCause::kFailed: return End(cause, "plant step failed");
    default: return End(cause, "");
  }
}

void PlantNode::Run(const std::atomic<bool>* stop, const std::atomic<int>* signal) {
  wall0_ = std::chrono::steady_clock::now();
  signal_ = signal;
  PublishStatus(svoc_lcm::status_t::STATE_RUNNING);
  if (o_.lockstep) {
    RunLockStep(stop);
  } else {
    RunWallClock(stop);
  }
}

}  // namespace

std::uint32_t SetupPlantProcess(const PlantNodeOptions& o) {
  rt::RtSetupOptions so;
  so.lock_memory = o.fifo_priority > 0;
  so.fifo_priority = o.fifo_priority;
  so.cpus = o.cpus;
  return rt::SetupProcess(so, "svoc-plant").degraded | rt::SetupThread(so, "svoc-plant").degraded;
}

PlantSummary RunPlantNode(const sim::Scenario& sc, const plant::PlantParams& pp, const PlantNodeOptions& o,
                          const std::atomic<bool>* stop, const std::atomic<int>* signal) {
  const std::uint32_t degraded = SetupPlantProcess(o);
  PlantNode node(sc, pp, o);
  node.summary().degraded = degraded;
  if (!node.Open()) return node.summary();
  node.Run(stop, signal);
  return node.summary();
}

}  // namespace svoc::plant_app
