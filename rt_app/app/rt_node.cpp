#include "rt_app/app/rt_node.hpp"

#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>

#include <lcm/lcm-cpp.hpp>

#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "rt_app/app/control_cycle.hpp"
#include "rt_app/app/log_writer.hpp"
#include "rt_app/app/node_shared.hpp"
#include "rt_app/app/ops_bridge.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/sim/setpoint_player.hpp"

namespace svoc::app {

struct RtNode::Impl {
  std::unique_ptr<control::Controller> ctrl;
  std::unique_ptr<sim::SetpointPlayer> setpoints;
  NodeShared shared;
  std::unique_ptr<ControlCycle> cycle;        // the RT thread's
  std::unique_ptr<lcm::LCM> ops;              // publish only (telemetry, status, acks)
  std::unique_ptr<io::UdpmReceiver> ops_rx;   // setpoints, resets, the plant's status
  std::unique_ptr<security::Verifier> verifier;
  std::unique_ptr<security::Signer> signer;   // SVOC_STATUS_RT (the plant trusts its end-of-run only signed)
  std::unique_ptr<LogWriter> log;
  std::unique_ptr<OpsBridge> bridge;          // the service thread's
  std::thread service;
  security::AuthCounts AuthCounts() const { return verifier ? verifier->counts() : security::AuthCounts{}; }
};

RtNode::RtNode(RtNodeOptions o, io::FrontEnd& fe) : opt_(std::move(o)), fe_(&fe), impl_(std::make_unique<Impl>()) {}

RtNode::~RtNode() {
  stop_ = true;
  impl_->shared.rt_done = true;
  if (impl_->service.joinable()) impl_->service.join();
  if (impl_->log) impl_->log->Close();
}

bool RtNode::Start(std::string* error) {
  rt::RtSetupOptions so;
  so.lock_memory = opt_.rt.lock_memory;
  so.prefault_heap_bytes = static_cast<std::size_t>(opt_.rt.prefault_heap_kb) * 1024;
  const rt::RtSetupReport rep = rt::SetupProcess(so, "svoc-rt");
  degraded_ |= rep.degraded;

  impl_->ctrl = control::MakeController(opt_.kind, opt_.cp);
  if (opt_.scenario) {
    const auto chk = impl_->ctrl->SetSetpoint(opt_.initial ? *opt_.initial : opt_.scenario->initial);
    if (!chk.ok()) {
      if (error) *error = opt_.scenario->file + (opt_.initial ? ": the inverter's initial setpoint: " : ": [initial]: ") + control::Describe(chk);
      return false;
    }
    impl_->setpoints = std::make_unique<sim::SetpointPlayer>(*opt_.scenario);
  }
  if (opt_.clock) {
    clock_ = opt_.clock;
  } else if (opt_.rt.clock == "wallclock") {
    own_clock_ = std::make_unique<rt::WallClock>(opt_.rt.period_ns, &stop_);
  } else {
    own_clock_ = std::make_unique<rt::LockStepClock>(*fe_, opt_.rt.lockstep_timeout_ms * 1'000'000, &stop_);
  }
  if (own_clock_) clock_ = own_clock_.get();
  rt::RunnerOptions ro;
  ro.max_consecutive_overruns = opt_.rt.max_consecutive_overruns;
  ro.max_consecutive_stalls = opt_.rt.max_consecutive_stalls;
  runner_ = std::make_unique<rt::CyclicRunner>(*clock_, ro);

  if (!opt_.log_path.empty()) {
    try {  // sized against the machine at start (CheckMemoryFits); a refusal here is still no crash
      impl_->log = std::make_unique<LogWriter>(static_cast<std::size_t>(opt_.rt.log_queue_batches), TelemetryLogSlotBytes());
    } catch (const std::bad_alloc&) {
      if (error) *error = "--log: cannot allocate the log ring of [rt] log_queue_batches = " + std::to_string(opt_.rt.log_queue_batches) + " events";
      return false;
    }
    if (!impl_->log->Open(opt_.log_path, error)) return false;
  }
  if (!opt_.ops_url.empty() && !OpenOpsBus(error)) return false;

  ControlCycleConfig cc;
  cc.ts_s = opt_.cp.ts_s;
  cc.lockstep = clock_->lock_step();
  cc.telemetry_decimate = opt_.rt.telemetry_decimate;
  cc.telemetry_full = opt_.rt.telemetry_full && impl_->ops;
  cc.telemetry_live = static_cast<bool>(impl_->ops);
  cc.stop_after = opt_.stop_after_samples;
  cc.start_sample = opt_.start_sample;
  cc.microgrid = opt_.microgrid;
  impl_->cycle = std::make_unique<ControlCycle>(cc, SupervisorConfig(opt_.rt, cc.lockstep), *impl_->ctrl,
                                                impl_->setpoints.get(), *fe_, *runner_, *clock_, impl_->shared);
  impl_->cycle->SetEndHook([](void* node) noexcept { static_cast<RtNode*>(node)->RequestStop(StopCause::kEnd); }, this);
  return true;
}

StreamSupervisorConfig SupervisorConfig(const RtConfig& rt, bool lock_step) {
  StreamSupervisorConfig c;
  c.lock_step = lock_step;
  c.meas_timeout_periods = rt.meas_timeout_periods;
  c.period_ns = rt.period_ns;
  c.lockstep_meas_timeout_ns = rt.lockstep_meas_timeout_ms * 1'000'000;
  c.stream_restart_samples = static_cast<std::uint64_t>(rt.stream_restart_samples);
  return c;
}

// The ops bus: LCM publishes; the bounded receive path (udpm_receiver.hpp) takes the commands and
// (LCM plant only) the plant's status; memq:// (in-process) receives nothing from anyone.
bool RtNode::OpenOpsBus(std::string* error) {
  Impl& im = *impl_;
  io::LcmUrl url;
  std::string why;
  if (!io::ParseLcmUrl(opt_.ops_url, &url, &why)) {
    if (error) *error = "ops bus \"" + opt_.ops_url + "\": " + why;
    return false;
  }
  im.ops = std::make_unique<lcm::LCM>(url.text);
  if (!im.ops->good()) {
    if (error) *error = "LCM: cannot open the ops bus " + url.text + " (run under scripts/netns.sh?)";
    return false;
  }
  if (opt_.auth.key) {
    im.verifier = std::make_unique<security::Verifier>(opt_.auth.key, opt_.auth.replay_window_s, security::UtimeNow());
    im.signer = std::make_unique<security::Signer>(opt_.auth.key);
  } else if (opt_.auth.require_auth && url.network()) {
    if (error) {
      *error = "[security] require_auth = true but no key is loaded (key file " + opt_.auth.key_file +
               "): create one with `svoc-fault keygen`, or give --key-file / $SVOC_KEY_FILE";
    }
    return false;
  }
  if (url.network()) {
    im.ops_rx = std::make_unique<io::UdpmReceiver>(url);
    if (!im.ops_rx->Open(error)) return false;
  }
  OpsBridgeOptions bo;
  bo.status_hz = opt_.rt.status_hz;
  bo.quiet = opt_.quiet;
  bo.plant_status = opt_.plant_status;
  bo.ch = opt_.channels;
  bo.key_file = opt_.auth.key ? opt_.auth.key->file : opt_.auth.key_file;
  im.bridge = std::make_unique<OpsBridge>(bo, *im.ops, im.ops_rx.get(), im.verifier.get(), im.signer.get(), im.log.get(),
                                          im.shared, [this] { return Snapshot(); },
                                          [this] { return RequestStop(StopCause::kPeer); });
  im.bridge->Subscribe();
  return true;
}

NodeSnapshot RtNode::Snapshot() const {
  const Impl& im = *impl_;
  const rt::RunnerStats& rs = runner_->stats();
  const StreamCounters& sc = im.cycle->supervisor().counters();
  NodeSnapshot s;
  s.state = im.shared.state.load();
  s.runner_tripped = rs.tripped.load();
  s.degraded = degraded_.load();
  s.lock_step = clock_->lock_step();
  s.sample = im.shared.last_sample.load();
  s.t_s = im.shared.last_t_s.load();
  s.cycles = rs.cycles.load();
  s.overruns = rs.overruns.load();
  s.overruns_consecutive_max = rs.max_consecutive_overruns.load();
  s.stalls = rs.stalls.load() + sc.stale.load();
  s.trip = im.shared.trip.Load();
  s.ctrl_mode = im.shared.trip.mode();
  s.resets = im.shared.resets.load();
  s.meas_timeouts = sc.meas_timeouts.load();
  s.sessions = sc.sessions.load();
  s.duplicates = sc.duplicates.load();
  s.meas_rejected = sc.rejected.load();
  s.fe = im.shared.fe.Load();
  s.telemetry_dropped = im.shared.telem_q->dropped();
  s.setpoints_accepted = im.shared.sp_accepted.load();
  s.setpoints_rejected = im.shared.sp_rejected.load() + im.shared.sp_rejected_queue.load();
  s.ops_decode_errors = im.shared.ops_decode_errors.load();
  s.ops_fragments_dropped = im.ops_rx ? im.ops_rx->stats().fragments_dropped : 0;
  if (im.log) {
    s.logging = true;
    s.log = im.log->stats();
  }
  s.latency_p99_ns = static_cast<std::int32_t>(runner_->latency().PercentileNs(0.99));
  s.latency_max_ns = static_cast<std::int32_t>(std::min<std::int64_t>(runner_->latency().max_ns(), INT32_MAX));
  s.compute_p99_ns = static_cast<std::int32_t>(runner_->compute().PercentileNs(0.99));
  s.compute_max_ns = static_cast<std::int32_t>(std::min<std::int64_t>(runner_->compute().max_ns(), INT32_MAX));
  s.mem = rt::ReadMemoryUse();
  s.auth = im.AuthCounts();
  s.stop_cause = stop_cause_.load();
  s.stop_signal = stop_signal_.load();
  return s;
}

// The RT thread's body: its setup, then the cyclic loop over the control cycle.
rt::RunExit RtNode::RunRtThread() {
  rt::RtSetupOptions so;
  so.lock_memory = false;
  so.prefault_stack_bytes = static_cast<std::size_t>(opt_.rt.prefault_stack_kb) * 1024;
  so.fifo_priority = opt_.rt.fifo_priority;
  so.cpus = opt_.rt.cpus;
  pthread_setname_np(pthread_self(), "svoc-rt-loop");
  degraded_ |= rt::SetupThread(so, "svoc-rt").degraded;
  if (opt_.on_started) opt_.on_started(degraded_.load());
  if (opt_.hardware && degraded_.load() != 0 && !opt_.rt.accept_degraded) {
    std::fprintf(stderr, "svoc-rt: REFUSING to drive hardware on a degraded run (%s); set [rt] accept_degraded = true to override\n",
                 rt::DescribeDegraded(degraded_.load()).c_str());
    RequestStop(StopCause::kFailed);
    return rt::RunExit::kStalled;
  }
  impl_->shared.state = svoc_lcm::status_t::STATE_RUNNING;
  ControlCycle& cycle = *impl_->cycle;
  if (opt_.on_rt_start) opt_.on_rt_start();
  const rt::RunExit exit = runner_->Run(
      [&](rt::CycleContext& ctx) noexcept {
        cycle.OnCycle(ctx);
        if (ctx.stop) RequestStop(StopCause::kEnd);
      },
      [&](int) noexcept { cycle.OnTimeout(); });
  if (opt_.on_rt_end) opt_.on_rt_end();
  return exit;
}

int RtNode::Run() {
  Impl& im = *impl_;
  if (im.bridge) im.service = std::thread([&im] { im.bridge->Run(); });
  const std::uint64_t stop_after = opt_.stop_after_samples;
  rt::RunExit exit = rt::RunExit::kStopped;
  const auto wall0 = std::chrono::steady_clock::now();
  std::thread rt_thread([&] { exit = RunRtThread(); });
  rt_thread.join();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const std::uint64_t samples = im.cycle->samples();
  const bool failed = exit == rt::RunExit::kStalled || (stop_after && samples < stop_after);
  SettleStopCause(exit, stop_after && samples >= stop_after);
  im.shared.state = failed ? svoc_lcm::status_t::STATE_FAILED : svoc_lcm::status_t::STATE_FINISHED;
  im.shared.rt_done = true;
  if (im.service.joinable()) im.service.join();

  FillSummary(exit, wall);
  return failed ? 1 : 0;
}

// After the run (both threads joined): the summary.
void RtNode::FillSummary(rt::RunExit exit, double wall) {
  Impl& im = *impl_;
  const NodeSnapshot s = Snapshot();
  summary_.cycles = s.cycles;
  summary_.samples = im.cycle->samples();
  summary_.duplicates = s.duplicates;
  summary_.stalls = s.stalls;
  summary_.overruns = s.overruns;
  summary_.telemetry_dropped = s.telemetry_dropped;
  summary_.setpoints_accepted = s.setpoints_accepted;
  summary_.setpoints_rejected = s.setpoints_rejected;
  summary_.fe = fe_->stats();
  summary_.auth = s.auth;
  summary_.wall_s = wall;
  summary_.steps_per_s = wall > 0 ? static_cast<double>(summary_.samples) / wall : 0.0;
  summary_.realtime_factor = summary_.steps_per_s * opt_.cp.ts_s;
  summary_.degraded = s.degraded;
  summary_.tripped = s.runner_tripped;
  summary_.trip = im.ctrl->telemetry().trip;
  summary_.resets = s.resets;
  summary_.meas_timeouts = s.meas_timeouts;
  summary_.sessions = s.sessions;
  if (im.log) {
    im.log->Close();
    summary_.log = im.log->stats();
    summary_.logging = true;
  }
  summary_.exit = exit;
  summary_.meas_rejected = s.meas_rejected;
  summary_.fragments_dropped = summary_.fe.fragments_dropped + s.ops_fragments_dropped;
  summary_.stop = static_cast<StopCause>(stop_cause_.load());
  summary_.stop_signal = stop_signal_.load();
  summary_.stop_detail = im.bridge ? im.bridge->stop_detail() : std::string();
  if (summary_.stop == StopCause::kPeerSilent) {
    summary_.stop_detail = "no measurement for " + std::to_string(opt_.rt.max_consecutive_stalls) + " waits of " +
                           std::to_string(opt_.rt.lockstep_timeout_ms) + " ms (the plant / board went silent)";
  } else if (summary_.stop == StopCause::kEnd) {
    summary_.stop_detail = std::to_string(summary_.samples) + " samples";
  } else if (summary_.stop == StopCause::kFailed) {
    summary_.stop_detail = "refused to drive hardware on a degraded run";
  }
}

// Why the run ended, if nothing said so yet (the loop at stop_after, a signal or the plant's
// announcement already did).
void RtNode::SettleStopCause(rt::RunExit exit, bool reached_end) noexcept {
  if (reached_end) RequestStop(StopCause::kEnd);
  if (exit == rt::RunExit::kStalled) RequestStop(StopCause::kPeerSilent);
  RequestStop(StopCause::kEnd);  // stopped with no cause given: the caller's (e.g. a test hook's) end
}

std::string RtSummary::DescribeStop() const {
  switch (stop) {
    case StopCause::kEnd: return "the scenario's end (" + stop_detail + ")";
    case StopCause::kPeer: return stop_detail;
    case StopCause::kSignal: return "signal " + SignalName(stop_signal);
    case StopCause::kPeerSilent:
    case StopCause::kFailed: return stop_detail;
    case StopCause::kNone: break;
  }
  return "unknown";
}

const control::Telemetry& RtNode::controller_telemetry() const { return impl_->ctrl->telemetry(); }

}  // namespace svoc::app
