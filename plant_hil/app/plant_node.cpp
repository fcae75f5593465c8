#include "plant_hil/app/plant_node.hpp"

#include <poll.h>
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
#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"
#include "plant_hil/app/command_guard.hpp"
#include "plant_hil/app/grid_event_msg.hpp"
#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"
#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/security/verified_message.hpp"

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

CommandLatency Percentiles(const rt::LatencyHistogram& h) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1e3; };
  return {h.count(), us(h.PercentileNs(0.5)), us(h.PercentileNs(0.99)), us(h.PercentileNs(0.999)), us(h.max_ns())};
}

// The plant as an LCM process: the buses, the handlers, the status, one run.
class PlantNode {
 public:
  PlantNode(const sim::Scenario& sc, const plant::PlantParams& pp, const PlantNodeOptions& o)
      : o_(o), plant_(sc, pp, o.solver, o.preroll_s), lcm_player_(lcm_sc_), guard_(board::kTripCurrentA),
        cmd_watchdog_(o.cmd_miss_limit) {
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
  // Waits up to timeout_ms for anything on either bus, then handles it.
  void Pump(int timeout_ms);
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
  std::unique_ptr<lcm::LCM> bus_, ops_;  // publish only
  std::unique_ptr<io::UdpmReceiver> bus_rx_, ops_rx_;
  std::unique_ptr<io::UdpmSender> meas_tx_;  // SVOC_MEAS: every step, without LCM's per-message allocation
  std::unique_ptr<security::Verifier> verifier_;  // null: require_auth = false
  std::unique_ptr<security::Signer> signer_;
  security::RateLimitedLog auth_log_;
  PlantSummary sum_;
  std::chrono::steady_clock::time_point wall0_ = std::chrono::steady_clock::now();
  // Lock-step: the sample whose command we wait for, and whether it came.
  std::uint64_t waiting_for_ = 0;
  bool have_cmd_ = false;
  io::Command cmd_{};  // newest accepted command (wall clock: any sample)
  std::uint64_t next_free_sample_ = 0;  // LCM events apply at >= this sample
  std::int64_t meas_seq_ = 0, status_seq_ = 0;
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
  io::LcmUrl control, ops;
  std::string why;
  if (!io::ParseLcmUrl(o_.control_url, &control, &why) || !control.network()) {
    sum_.error = "control bus \"" + o_.control_url + "\": " + (why.empty() ? "must be a udpm:// bus" : why);
    return false;
  }
  bus_ = std::make_unique<lcm::LCM>(control.text);
  bus_rx_ = std::make_unique<io::UdpmReceiver>(control);
  meas_tx_ = std::make_unique<io::UdpmSender>(control);
  if (!bus_->good() || !bus_rx_->Open(&why) || !meas_tx_->Open(&why)) {
    sum_.error = "LCM: cannot open " + control.text + " (no multicast route? run under scripts/netns.sh) " + why;
    return false;
  }
  if (!o_.ops_url.empty()) {
    if (!io::ParseLcmUrl(o_.ops_url, &ops, &why)) {
      sum_.error = "ops bus \"" + o_.ops_url + "\": " + why;
      return false;
    }
    ops_ = std::make_unique<lcm::LCM>(ops.text);
    if (!ops_->good()) {
      sum_.error = "LCM: cannot open the ops bus " + ops.text;
      return false;
    }
    if (ops.network()) {
      ops_rx_ = std::make_unique<io::UdpmReceiver>(ops);
      if (!ops_rx_->Open(&why)) {
        sum_.error = why;
        return false;
      }
    }
  }
  if (o_.auth.key) {
    verifier_ = std::make_unique<security::Verifier>(o_.auth.key, o_.auth.replay_window_s, security::UtimeNow());
    signer_ = std::make_unique<security::Signer>(o_.auth.key);
  } else if (o_.auth.require_auth) {
    sum_.error = "[security] require_auth = true but no key is loaded (key file " + o_.auth.key_file +
                 "): create one with `svoc-fault keygen`, or give --key-file / $SVOC_KEY_FILE";
    return false;
  }
  bus_rx_->Subscribe(ch::kCommand, [this](const std::uint8_t* d, std::size_t n, std::string_view) { OnCommand(d, n); });
  bus_rx_->Subscribe(ch::kGridEvent, [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnGridEvent(d, n, c); });
  if (ops_rx_) {
    ops_rx_->Subscribe(ch::kStatusRt, [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnRtStatus(d, n, c); });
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

// SVOC_GRID_EVENT: verified like svoc-rt's commands (security/verified_message.hpp), then judged and
// scheduled (grid_event_msg.hpp); every outcome is acked.
void PlantNode::OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  svoc_lcm::grid_event_ack_t ack{};
  ack.utime = io::UtimeNow();
  app::HandleVerified<svoc_lcm::grid_event_t>(
      verifier_.get(), auth_log_, {"svoc-plant", "grid event", "nothing applied"}, channel, data, size,
      &sum_.decode_errors,
      [&](std::int64_t seq, std::int8_t error) {
        if (verifier_) sum_.auth = verifier_->counts();
        ack.seq = seq;
        ack.accepted = false;
        ack.sample = -1;
        ack.error = error;
        bus_->publish(ch::kGridEventAck, &ack);
      },
      [&](const svoc_lcm::grid_event_t& e) {
        if (verifier_) sum_.auth = verifier_->counts();
        ack.seq = e.seq;
        if (e.breaker != svoc_lcm::grid_event_t::BREAKER_NONE) {  // island / reconnect: a microgrid's breaker
          ack.sample = -1;
          ack.error = svoc_lcm::grid_event_ack_t::ERROR_NO_BREAKER;
          ack.reason = "this plant has no grid breaker (a single-inverter scenario; a microgrid scenario has one)";
          ++sum_.grid_events_rejected;
          if (!o_.quiet) std::fprintf(stderr, "svoc-plant: grid event seq %lld rejected: %s\n", static_cast<long long>(e.seq), ack.reason.c_str());
          bus_->publish(ch::kGridEventAck, &ack);
          return;
        }
        const GridEventCheck chk = ApplyGridEvent(e, ts_, next_free_sample_, &lcm_sc_, &sum_, &ack);
        if (!o_.quiet) {
          if (chk.ok()) {
            std::fprintf(stderr, "svoc-plant: grid event seq %lld accepted for sample %llu\n", static_cast<long long>(e.seq),
                         static_cast<unsigned long long>(ack.sample));
          } else {
            std::fprintf(stderr, "svoc-plant: grid event seq %lld rejected: %s\n", static_cast<long long>(e.seq),
                         chk.Describe().c_str());
          }
        }
        bus_->publish(ch::kGridEventAck, &ack);
      });
  if (verifier_) sum_.auth = verifier_->counts();
}

// SVOC_STATUS_RT: svoc-rt's signed announcement of the end of its run ends this one (run_end.hpp).
void PlantNode::OnRtStatus(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  const app::PeerStatus p = app::JudgePeerStatus(verifier_.get(), channel, data, size);
  if (verifier_) sum_.auth = verifier_->counts();
  if (!p.Trusted()) {
    if (!p.decoded) ++sum_.decode_errors;
    if (p.auth != security::Reason::kOk) {
      auth_log_.Print(security::DescribeRejection("svoc-plant", "status", p.decoded, std::string(channel), p.auth, data,
                                                  size, p.decoded ? p.st.seq : -1, "ignored"));
    }
    return;
  }
  if (p.Ended(svoc_lcm::status_t::ROLE_RT) && !peer_ended_) {
    peer_ended_ = true;
    peer_sample_ = p.st.sample;
    peer_why_ = p.Describe("svoc-rt");
  }
}

void PlantNode::Pump(int timeout_ms) {
  pollfd fds[2] = {{bus_rx_->fd(), POLLIN, 0}, {ops_rx_ ? ops_rx_->fd() : -1, POLLIN, 0}};
  if (::poll(fds, 2, timeout_ms) <= 0) return;
  if (fds[0].revents & POLLIN) bus_rx_->Poll();
  if (fds[1].revents & POLLIN) ops_rx_->Poll();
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
  if (!meas_tx_->Publish(ch::kMeasurement, mm)) ++sum_.publish_errors;
}

void PlantNode::PublishStatus(std::int8_t state) {
  if (!ops_) return;
  svoc_lcm::status_t st{};
  st.utime = io::UtimeNow();
  st.seq = status_seq_++;
  st.role = svoc_lcm::status_t::ROLE_PLANT;
  st.state = state;
  st.degraded = static_cast<std::int32_t>(sum_.degraded);
  st.clock = o_.lockstep ? svoc_lcm::status_t::CLOCK_LOCKSTEP : svoc_lcm::status_t::CLOCK_WALLCLOCK;
  st.sample = static_cast<std::int64_t>(plant_.sample());
  st.t_s = static_cast<double>(plant_.sample()) * ts_;
  st.cycles = static_cast<std::int64_t>(sum_.steps);
  st.rx = static_cast<std::int64_t>(sum_.steps);
  st.tx = meas_seq_;
  st.duplicates = static_cast<std::int64_t>(sum_.retransmits);
  st.decode_errors = static_cast<std::int64_t>(sum_.decode_errors);
  st.grid_events_applied = static_cast<std::int64_t>(sum_.grid_events_applied);
  st.grid_events_rejected = static_cast<std::int64_t>(sum_.grid_events_rejected);
  st.auth_rejected_unauthenticated = static_cast<std::int64_t>(sum_.auth.unauthenticated);
  st.auth_rejected_bad_mac = static_cast<std::int64_t>(sum_.auth.bad_mac);
  st.auth_rejected_replayed = static_cast<std::int64_t>(sum_.auth.replayed);
  st.auth_rejected_stale = static_cast<std::int64_t>(sum_.auth.stale);
  st.commands_rejected = static_cast<std::int64_t>(guard_.rejected());
  st.tripped = guard_.latched();
  st.lcm_fragments_dropped = static_cast<std::int64_t>(bus_rx_->stats().fragments_dropped +
                                                       (ops_rx_ ? ops_rx_->stats().fragments_dropped : 0));
  st.stop_cause = static_cast<std::int8_t>(sum_.stop);
  st.stop_signal = sum_.stop_signal;
  const rt::MemoryUse mu = rt::ReadMemoryUse();
  st.rss_kb = mu.rss_kb;
  st.rss_peak_kb = mu.rss_peak_kb;
  if (signer_) signer_->Sign(ch::kStatusPlant, &st);
  ops_->publish(ch::kStatusPlant, &st);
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
  sum_.fragments_dropped = bus_rx_->stats().fragments_dropped + (ops_rx_ ? ops_rx_->stats().fragments_dropped : 0);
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
    const plant::StepStatus st = plant_.Step(Inputs(cmd_, true));
    if (st != plant::StepStatus::kOk) {
      return End(app::StopCause::kFailed, "t=" + std::to_string(static_cast<double>(k) * ts_) +
                                              " s: plant step failed: " + plant::ToString(st));
    }
    ++sum_.steps;
    if ((sum_.steps & 255) == 0) {
      const std::int64_t now = rt::MonotonicNs();
      if (now >= next_status_ns) {
        PublishStatus(svoc_lcm::status_t::STATE_RUNNING);
        next_status_ns = now + 100'000'000;
      }
    }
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
    bus_rx_->Poll();
    if (ops_rx_) ops_rx_->Poll();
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

PlantSummary RunPlantNode(const sim::Scenario& sc, const plant::PlantParams& pp, const PlantNodeOptions& o,
                          const std::atomic<bool>* stop, const std::atomic<int>* signal) {
  rt::RtSetupOptions so;
  so.lock_memory = o.fifo_priority > 0;
  so.fifo_priority = o.fifo_priority;
  so.cpus = o.cpus;
  const std::uint32_t degraded = rt::SetupProcess(so, "svoc-plant").degraded | rt::SetupThread(so, "svoc-plant").degraded;
  PlantNode node(sc, pp, o);
  node.summary().degraded = degraded;
  if (!node.Open()) return node.summary();
  node.Run(stop, signal);
  return node.summary();
}

}  // namespace svoc::plant_app
