#include "app/rt_node.hpp"
#include "app/setpoint_msg.hpp"

#include <poll.h>
#include <pthread.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/reset_ack_t.hpp>
#include <svoc_lcm/reset_t.hpp>
#include <svoc_lcm/setpoint_ack_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>
#include <svoc_lcm/status_t.hpp>
#include <ctime>
#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "app/log_writer.hpp"
#include "app/sample_stream.hpp"
#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "runtime/spsc_queue.hpp"
#include "security/auth.hpp"
#include "sim/scenario_player.hpp"

namespace svoc::app {
namespace ch = io::lcm_channels;

namespace {

struct TelemetrySample {  // one cycle, RT -> service thread
  io::Measurement m;
  control::ControllerOutputs out;
  control::Telemetry tel;
  std::int32_t wake_latency_ns = 0, compute_ns = 0;
  std::uint64_t overruns = 0;
  bool full = false, live = false;  // publish on SVOC_TELEM_FULL / SVOC_TELEM
  // Sequence numbers assigned on the RT thread for every sample meant for a channel, so a sample
  // dropped at the queue shows as a gap in the receiver's sequence.
  std::int64_t full_seq = -1, live_seq = -1;
};

struct SetpointRequest {
  std::int64_t seq = 0;
  control::PowerSetpoint sp;
};
struct SetpointAck {
  std::int64_t seq = 0;
  std::uint64_t sample = 0;
  control::SetpointCheck chk;
  bool queue_full = false;
};

struct ResetRequest {
  std::int64_t seq = 0;
};
struct ResetAck {
  std::int64_t seq = 0;
  std::int64_t sample = -1;
  bool accepted = false;
  std::int8_t error = 0;  // reset_ack_t.error
  std::int8_t cleared = 0;
};

template <typename A>
void Inc(A& a) noexcept {
  a.store(a.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

void FillTelemetry(const TelemetrySample& s, std::int64_t seq, std::int64_t dropped, svoc_lcm::telemetry_t* o) {
  auto cpx = [](const control::Complex& z, double* d) {
    d[0] = z.real();
    d[1] = z.imag();
  };
  o->utime = io::UtimeNow();
  o->seq = seq;
  o->sample = static_cast<std::int64_t>(s.m.sample);
  o->t_s = s.m.t_s;
  o->dropped = dropped;
  for (int x = 0; x < 3; ++x) {
    o->v_pcc_v[x] = s.m.v_pcc_v[x];
    o->i_inv_a[x] = s.m.i_inv_a[x];
    o->v_grid_v[x] = s.m.v_grid_v[x];
    o->v_inv_ref_v[x] = s.out.v_inv_ref_v[x];
    o->v_ref_re_v[x] = s.tel.v_ref[x].real();
    o->v_ref_im_v[x] = s.tel.v_ref[x].imag();
    o->p_w[x] = s.tel.p_w[x];
    o->q_var[x] = s.tel.q_var[x];
    o->v_pcc_rms_v[x] = s.tel.v_pcc_rms_v[x];
    o->i_inv_rms_a[x] = s.tel.i_inv_rms_a[x];
    o->i_ref_a[x] = s.tel.i_ref_a[x];
    o->i_ref_dq_pk_a[x] = s.tel.i_ref_dq_pk_a[x];
    o->limiting[x] = s.tel.limiting[x];
    o->faulty[x] = s.tel.faulty[x];
    o->p_target_w[x] = s.tel.setpoint_target.p_w[x];
    o->q_target_var[x] = s.tel.setpoint_target.q_var[x];
    o->p_applied_w[x] = s.tel.setpoint_applied.p_w[x];
    o->q_applied_var[x] = s.tel.setpoint_applied.q_var[x];
  }
  o->v_dc_v = s.m.v_dc_v;
  o->gates_enabled = s.out.gates_enabled;
  o->mode = static_cast<std::int8_t>(s.tel.mode);
  o->estimator = static_cast<std::int8_t>(s.tel.estimator);
  o->freq_hz = s.tel.freq_hz;
  cpx(s.tel.v_seq.pos, o->v_pos_v);
  cpx(s.tel.v_seq.neg, o->v_neg_v);
  cpx(s.tel.v_seq.zero, o->v_zero_v);
  cpx(s.tel.i_fb_seq.pos, o->i_fb_pos_a);
  cpx(s.tel.i_fb_seq.neg, o->i_fb_neg_a);
  cpx(s.tel.i_fb_seq.zero, o->i_fb_zero_a);
  o->wake_latency_ns = s.wake_latency_ns;
  o->compute_ns = s.compute_ns;
  o->overruns = static_cast<std::int64_t>(s.overruns);
}

}  // namespace

struct RtNode::Impl {
  std::unique_ptr<control::Controller> ctrl;
  std::unique_ptr<sim::SetpointPlayer> setpoints;
  std::unique_ptr<rt::SpscQueue<TelemetrySample, 8192>> telem_q = std::make_unique<rt::SpscQueue<TelemetrySample, 8192>>();
  rt::SpscQueue<SetpointRequest, 64> sp_q;
  rt::SpscQueue<SetpointAck, 64> ack_q;
  rt::SpscQueue<ResetRequest, 16> reset_q;
  rt::SpscQueue<ResetAck, 16> reset_ack_q;
  std::unique_ptr<lcm::LCM> ops;              // publish only (telemetry, status, acks)
  std::unique_ptr<io::UdpmReceiver> ops_rx;   // setpoints, resets, the plant's status
  std::thread service;
  std::atomic<bool> rt_done{false};
  std::atomic<std::int8_t> state{0};  // status_t.state
  // RT-thread counters (single writer), read by the service thread.
  std::atomic<std::int64_t> last_sample{-1};
  std::atomic<double> last_t_s{0.0};
  std::atomic<std::uint64_t> duplicates{0}, stale{0}, sp_accepted{0}, sp_rejected{0};
  std::atomic<std::uint64_t> fe_rx{0}, fe_tx{0}, fe_rx_dropped{0}, fe_tx_dropped{0}, fe_decode{0}, fe_gaps{0};
  std::atomic<std::uint64_t> sp_rejected_queue{0};  // service thread
  std::atomic<std::uint64_t> resets{0}, meas_timeouts{0}, sessions{0};
  // The controller's latched trip, published by the RT thread when it changes.
  std::atomic<std::int8_t> trip_cause{0}, trip_phase{-1}, ctrl_mode{0};
  std::atomic<double> trip_value{0.0}, trip_limit{0.0};
  std::atomic<std::int64_t> trip_sample{0};
  std::atomic<bool> trip_reached{false};
  std::atomic<const char*> trip_what{nullptr};
  std::atomic<std::uint64_t> ops_decode_errors{0};  // service thread: malformed setpoints
  std::atomic<std::uint64_t> fe_frags{0}, meas_rejected{0};  // RT thread
  // Command authentication (service thread only; counts read by status and the summary).
  std::unique_ptr<security::Verifier> verifier;
  std::unique_ptr<security::Signer> signer;  // SVOC_STATUS_RT (the plant trusts its end-of-run only signed)
  security::RateLimitedLog auth_log;
  security::AuthCounts AuthCounts() const { return verifier ? verifier->counts() : security::AuthCounts{}; }
  std::string stop_detail;  // service thread; read after it is joined
  RtNode* node = nullptr;

  // SVOC_STATUS_PLANT (only wired to the LCM plant): the plant's signed announcement of the end of its
  // run stops this one (run_end.hpp); anything unauthenticated is rejected, counted, changes nothing.
  void OnPlantStatus(const std::uint8_t* data, std::size_t size, std::string_view channel) {
    const PeerStatus p = JudgePeerStatus(verifier.get(), channel, data, size);
    if (!p.Trusted()) {
      if (!p.decoded) Inc(ops_decode_errors);
      if (p.auth != security::Reason::kOk) {
        auth_log.Print(security::DescribeRejection("svoc-rt", "status", p.decoded, std::string(channel), p.auth, data, size,
                                                   p.decoded ? p.st.seq : -1, "ignored"));
      }
      return;
    }
    if (p.Ended(2)) {
      const std::string why = p.Describe("svoc-plant");
      if (node->RequestStop(StopCause::kPeer)) stop_detail = why;
    }
  }

  // SVOC_RESET, on the service thread: authenticated like a setpoint (a forged reset would clear a
  // protection trip), then queued for the RT thread.
  void OnReset(const std::uint8_t* data, std::size_t size, const std::string& channel) {
    svoc_lcm::reset_t msg{};
    const bool decoded = msg.decode(data, 0, static_cast<int>(size)) >= 0;
    svoc_lcm::reset_ack_t ack{};
    ack.utime = io::UtimeNow();
    ack.seq = decoded ? msg.seq : -1;
    ack.sample = -1;
    if (verifier) {
      const security::Reason r = verifier->CheckAs<svoc_lcm::reset_t>(channel, data, size, security::UtimeNow());
      if (r != security::Reason::kOk) {
        ack.error = security::AckError(r);
        ops->publish(ch::kResetAck, &ack);
        auth_log.Print(security::DescribeRejection("svoc-rt", "reset", decoded, channel, r, data, size, ack.seq, "nothing cleared"));
        return;
      }
    }
    if (!decoded) {
      Inc(ops_decode_errors);
      return;
    }
    if (!reset_q.TryPush(ResetRequest{msg.seq})) {
      ack.error = 3;
      ops->publish(ch::kResetAck, &ack);
    }
  }

  // SVOC_SETPOINT, on the service thread: authenticate the raw bytes, then decode, then queue for
  // the RT thread. A rejected one is acked with the reason and never reaches the controller.
  void OnSetpoint(const std::uint8_t* data, std::size_t size, const std::string& channel) {
    svoc_lcm::setpoint_t msg{};
    const bool decoded = msg.decode(data, 0, static_cast<int>(size)) >= 0;
    if (verifier) {
      const security::Reason r = verifier->CheckAs<svoc_lcm::setpoint_t>(channel, data, size, security::UtimeNow());
      if (r != security::Reason::kOk) {
        svoc_lcm::setpoint_ack_t ack{};
        ack.utime = io::UtimeNow();
        ack.seq = decoded ? msg.seq : -1;  // unauthenticated: echoed only so the sender can match it
        ack.sample = last_sample.load();
        ack.accepted = false;
        ack.error = security::AckError(r);
        ack.phase = -1;
        ops->publish(ch::kSetpointAck, &ack);
        auth_log.Print(security::DescribeRejection("svoc-rt", "setpoint", decoded, channel, r, data, size, ack.seq, "nothing applied"));
        return;
      }
    }
    if (!decoded) {
      Inc(ops_decode_errors);
      return;
    }
    SetpointRequest req;
    req.seq = msg.seq;
    req.sp = SetpointFromLcm(msg);
    if (!sp_q.TryPush(req)) {
      Inc(sp_rejected_queue);
      svoc_lcm::setpoint_ack_t ack{};
      ack.utime = io::UtimeNow();
      ack.seq = req.seq;
      ack.error = 3;
      ack.phase = -1;
      ops->publish(ch::kSetpointAck, &ack);
    }
  }
  // RT-thread state.
  bool have_last = false;
  io::Command last_cmd{};
  std::uint64_t samples = 0;
  std::int64_t status_seq = 0;
  std::unique_ptr<LogWriter> log;
  template <typename M>
  void Log(const char* channel, const M& msg) noexcept {
    if (log) log->Push(channel, msg, io::UtimeNow());
  }
};

RtNode::RtNode(RtNodeOptions o, io::FrontEnd& fe) : opt_(std::move(o)), fe_(&fe), impl_(std::make_unique<Impl>()) {}

RtNode::~RtNode() {
  stop_ = true;
  impl_->rt_done = true;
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
    const auto chk = impl_->ctrl->SetSetpoint(opt_.scenario->initial);
    if (!chk.ok()) {
      if (error) *error = opt_.scenario->file + ": [initial]: " + control::Describe(chk);
      return false;
    }
    impl_->setpoints = std::make_unique<sim::SetpointPlayer>(*opt_.scenario);
  }
  if (opt_.rt.clock == "wallclock") {
    clock_ = std::make_unique<rt::WallClock>(opt_.rt.period_ns, &stop_);
  } else {
    clock_ = std::make_unique<rt::LockStepClock>(*fe_, opt_.rt.lockstep_timeout_ms * 1'000'000, &stop_);
  }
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
  return true;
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
  im.node = this;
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
  if (!url.network()) return true;
  im.ops_rx = std::make_unique<io::UdpmReceiver>(url);
  if (!im.ops_rx->Open(error)) return false;
  im.ops_rx->Subscribe(ch::kSetpoint, [&im](const std::uint8_t* d, std::size_t n, std::string_view c) {
    im.OnSetpoint(d, n, std::string(c));
  });
  im.ops_rx->Subscribe(ch::kReset, [&im](const std::uint8_t* d, std::size_t n, std::string_view c) {
    im.OnReset(d, n, std::string(c));
  });
  if (opt_.plant_status) {
    im.ops_rx->Subscribe(ch::kStatusPlant, [&im](const std::uint8_t* d, std::size_t n, std::string_view c) {
      im.OnPlantStatus(d, n, c);
    });
  }
  return true;
}

int RtNode::Run() {
  Impl& im = *impl_;
  const double ts = opt_.cp.ts_s;
  const bool lockstep = clock_->lock_step();
  const int decim = opt_.rt.telemetry_decimate;
  const bool full = opt_.rt.telemetry_full && im.ops;
  const bool live = static_cast<bool>(im.ops);

  // ---- service thread (non-RT): ops bus, telemetry, status ----
  if (im.ops) {
    im.service = std::thread([this, &im] {
      svoc_lcm::telemetry_t tm;
      auto batch = std::make_unique<svoc_lcm::telemetry_batch_t>();
      std::int64_t batch_seq = 0;
      int idle_polls = 0;
      std::uint64_t publish_errors = 0;
      svoc_lcm::status_t st;
      std::int8_t printed_cause = 0;
      auto flush = [&] {
        if (batch->count == 0) return;
        batch->utime = io::UtimeNow();
        batch->seq = batch_seq++;
        batch->first_sample = batch->samples[0].sample;
        if (im.ops->publish(ch::kTelemetryFull, batch.get()) != 0) ++publish_errors;
        im.Log(ch::kTelemetryFull, *batch);
        batch->count = 0;
        idle_polls = 0;
      };
      const auto period = std::chrono::duration<double>(1.0 / opt_.rt.status_hz);
      auto next_status = std::chrono::steady_clock::now();
      auto publish_status = [&] {
        FillStatus(&st);
        if (im.signer) im.signer->Sign(ch::kStatusRt, &st);
        im.ops->publish(ch::kStatusRt, &st);
        im.Log(ch::kStatusRt, st);
        if (st.trip_cause != printed_cause) {
          printed_cause = st.trip_cause;
          if (st.trip_cause != 0) {
            control::TripInfo t;
            t.cause = static_cast<control::TripCause>(st.trip_cause);
            t.phase = st.trip_phase;
            t.value = st.trip_value;
            t.limit = st.trip_limit;
            t.sample = static_cast<std::uint64_t>(st.trip_sample);
            t.reached = im.trip_reached.load();
            t.what = im.trip_what.load();
            std::fprintf(stderr, "svoc-rt: TRIPPED: %s\n", control::Describe(t).c_str());
          }
        }
      };
      auto drain = [&] {
        TelemetrySample s;
        while (im.telem_q->TryPop(&s)) {
          const auto dropped = static_cast<std::int64_t>(im.telem_q->dropped());
          if (s.full) {
            FillTelemetry(s, s.full_seq, dropped, &batch->samples[batch->count++]);
            if (batch->count == 20) flush();
          }
          if (s.live) {
            FillTelemetry(s, s.live_seq, dropped, &tm);
            im.ops->publish(ch::kTelemetry, &tm);
          }
        }
        ResetAck ra;
        while (im.reset_ack_q.TryPop(&ra)) {
          svoc_lcm::reset_ack_t ack{};
          ack.utime = io::UtimeNow();
          ack.seq = ra.seq;
          ack.sample = ra.sample;
          ack.accepted = ra.accepted;
          ack.error = ra.error;
          ack.cleared_cause = ra.cleared;
          im.ops->publish(ch::kResetAck, &ack);
          if (!opt_.quiet) {
            if (ra.accepted) {
              std::fprintf(stderr, "svoc-rt: operator reset seq %lld at sample %lld cleared the %s trip; synchronising\n",
                           static_cast<long long>(ra.seq), static_cast<long long>(ra.sample),
                           control::TripCauseName(static_cast<control::TripCause>(ra.cleared)));
            } else {
              std::fprintf(stderr, "svoc-rt: operator reset seq %lld: nothing was tripped\n", static_cast<long long>(ra.seq));
            }
          }
        }
        SetpointAck a;
        while (im.ack_q.TryPop(&a)) {
          svoc_lcm::setpoint_ack_t ack{};
          ack.utime = io::UtimeNow();
          ack.seq = a.seq;
          ack.sample = static_cast<std::int64_t>(a.sample);
          ack.accepted = a.chk.ok();
          ack.error = static_cast<std::int8_t>(a.chk.error);
          ack.phase = static_cast<std::int8_t>(a.chk.phase);
          ack.is_q = a.chk.is_q;
          ack.value = a.chk.value;
          ack.limit_va = a.chk.limit_va;
          im.ops->publish(ch::kSetpointAck, &ack);
          if (!a.chk.ok() && !opt_.quiet) {
            std::fprintf(stderr, "svoc-rt: setpoint seq %lld rejected at sample %llu: %s\n",
                         static_cast<long long>(a.seq), static_cast<unsigned long long>(a.sample),
                         control::Describe(a.chk).c_str());
          }
        }
      };
      while (!im.rt_done.load()) {
        if (im.ops_rx) {
          im.ops_rx->Wait(1);
        } else {
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        drain();
        if (batch->count && ++idle_polls > 50) flush();  // a slow run: hold samples <= ~50 ms
        if (std::chrono::steady_clock::now() >= next_status) {
          publish_status();
          next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        }
      }
      drain();
      flush();
      for (int i = 0; i < 3; ++i) publish_status();  // final: state finished / failed, why (repeated: udp)
      if (publish_errors) std::fprintf(stderr, "svoc-rt: %llu telemetry publishes failed\n", (unsigned long long)publish_errors);
    });
  }

  // ---- RT thread ----
  rt::RtSetupOptions so;
  so.lock_memory = false;
  so.prefault_stack_bytes = static_cast<std::size_t>(opt_.rt.prefault_stack_kb) * 1024;
  so.fifo_priority = opt_.rt.fifo_priority;
  so.cpus = opt_.rt.cpus;
  const std::uint64_t stop_after = opt_.stop_after_samples;
  rt::RunExit exit = rt::RunExit::kStopped;
  std::uint32_t thread_degraded = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  std::thread rt_thread([&] {
    pthread_setname_np(pthread_self(), "svoc-rt-loop");
    thread_degraded = rt::SetupThread(so, "svoc-rt").degraded;
    degraded_ |= thread_degraded;
    if (opt_.on_started) opt_.on_started(degraded_.load());
    if (opt_.hardware && degraded_.load() != 0 && !opt_.rt.accept_degraded) {
      std::fprintf(stderr, "svoc-rt: REFUSING to drive hardware on a degraded run (%s); set [rt] accept_degraded = true to override\n",
                   rt::DescribeDegraded(degraded_.load()).c_str());
      exit = rt::RunExit::kStalled;
      RequestStop(StopCause::kFailed);
      return;
    }
    im.state = 1;
    control::Controller& ctrl = *im.ctrl;
    control::ControllerInputs in;
    control::ControllerOutputs out;
    TelemetrySample ts_sample;
    std::int64_t full_seq = 0, live_seq = 0;
    const auto& rstats = runner_->stats();
    if (opt_.on_rt_start) opt_.on_rt_start();
    // ---- measurement watchdog, sessions, trips and operator resets (all on this thread) ----
    // Armed by the first measurement of a stream. Wall clock: meas_timeout_periods periods without a
    // fresh measurement; lock-step: lockstep_meas_timeout_ms without one -> latched "measurement
    // timeout" trip; from then on every command is the safe state. The next measurement starts a new
    // stream (the plant / board restarted): the trip stays latched until an operator reset. A sample
    // counter that goes BACKWARDS (not a retransmission of the last sample) is a restarted sender
    // that the watchdog did not see when it jumps back by more than stream_restart_samples: latched
    // "stale measurements" trip at once, new stream. A smaller step back is a reordered or repeated
    // sample: held by the controller, counted, tripped after max_bad_samples in a row.
    const int meas_timeout_periods = opt_.rt.meas_timeout_periods;
    const auto stream_restart_samples = static_cast<std::uint64_t>(opt_.rt.stream_restart_samples);
    const std::int64_t lockstep_meas_timeout_ns = opt_.rt.lockstep_meas_timeout_ms * 1'000'000;
    const double period_ms = lockstep ? 0.0 : static_cast<double>(opt_.rt.period_ns) * 1e-6;
    int no_meas_periods = 0;
    bool link_lost = false, streaming = false;
    std::int64_t last_meas_ns = 0;
    control::TripCause published_cause = control::TripCause::kNone;
    auto set_inputs = [&](const io::Measurement& m) noexcept {
      in.sample = m.sample;
      in.t_s = m.t_s;
      in.v_pcc_v = m.v_pcc_v;
      in.i_inv_a = m.i_inv_a;
      in.v_grid_v = m.v_grid_v;
      in.v_dc_v = m.v_dc_v;
    };
    auto publish_trip = [&]() noexcept {
      const control::Telemetry& t = ctrl.telemetry();
      im.ctrl_mode.store(static_cast<std::int8_t>(t.mode), std::memory_order_relaxed);
      if (t.trip.cause == published_cause) return;
      published_cause = t.trip.cause;
      im.trip_phase.store(static_cast<std::int8_t>(t.trip.phase), std::memory_order_relaxed);
      im.trip_value.store(t.trip.value, std::memory_order_relaxed);
      im.trip_limit.store(t.trip.limit, std::memory_order_relaxed);
      im.trip_sample.store(static_cast<std::int64_t>(t.trip.sample), std::memory_order_relaxed);
      im.trip_reached.store(t.trip.reached, std::memory_order_relaxed);
      im.trip_what.store(t.trip.what, std::memory_order_relaxed);
      im.trip_cause.store(static_cast<std::int8_t>(t.trip.cause), std::memory_order_release);
    };
    auto make_safe_last = [&]() noexcept {
      im.last_cmd.v_inv_ref_v = {0.0, 0.0, 0.0};
      im.last_cmd.modulation = {0.0, 0.0, 0.0};
      im.last_cmd.gates_enabled = false;
    };
    auto trip = [&](control::TripCause cause, double value, double limit, const char* what = nullptr) noexcept {
      control::TripInfo t;
      t.cause = cause;
      t.value = value;
      t.limit = limit;
      t.what = what;
      t.sample = static_cast<std::uint64_t>(std::max<std::int64_t>(0, im.last_sample.load(std::memory_order_relaxed)));
      ctrl.TripExternal(t);
      make_safe_last();
      publish_trip();
    };
    auto meas_timeout = [&](double elapsed_ms, double limit_ms) noexcept {
      link_lost = true;
      Inc(im.meas_timeouts);
      trip(control::TripCause::kMeasurementTimeout, elapsed_ms, limit_ms);
    };
    // reset_t: clears the controller's latched trip and re-arms the overrun policy. Refused while no
    // measurements arrive (it would only trip again, or, worse, be applied later by surprise).
    auto handle_resets = [&](std::int64_t sample) noexcept {
      ResetRequest rr;
      while (im.reset_q.TryPop(&rr)) {
        ResetAck a;
        a.seq = rr.seq;
        a.sample = sample;
        const control::TripCause cause = ctrl.telemetry().trip.cause;
        if (link_lost || !streaming) {
          a.error = 2;
        } else if (cause != control::TripCause::kNone || rstats.tripped.load(std::memory_order_relaxed)) {
          ctrl.ResetTrip();
          runner_->Rearm();
          a.accepted = true;
          a.cleared = static_cast<std::int8_t>(cause);
          Inc(im.resets);
          publish_trip();
        } else {
          a.error = 1;
        }
        im.reset_ack_q.TryPush(a);
      }
    };
    auto on_timeout = [&](int) noexcept {  // lock-step: a wait for a measurement timed out
      handle_resets(-1);
      if (!streaming || link_lost) return;
      const std::int64_t elapsed = rt::MonotonicNs() - last_meas_ns;
      if (elapsed >= lockstep_meas_timeout_ns) {
        meas_timeout(static_cast<double>(elapsed) * 1e-6, static_cast<double>(lockstep_meas_timeout_ns) * 1e-6);
      }
    };
    exit = runner_->Run([&](rt::CycleContext& ctx) noexcept {
      io::Measurement m;
      if (!fe_->Read(&m)) {  // wall clock: no fresh measurement this period
        if (!lockstep) {
          Inc(im.stale);
          handle_resets(-1);
          if (streaming && !link_lost && ++no_meas_periods >= meas_timeout_periods) {
            meas_timeout(no_meas_periods * period_ms, meas_timeout_periods * period_ms);
          }
          if (im.have_last) fe_->Write(im.last_cmd);
        }
        return;
      }
      const auto last = static_cast<std::uint64_t>(im.last_sample.load(std::memory_order_relaxed));
      const SampleVerdict verdict = ClassifySample(!streaming || link_lost, im.have_last, last, m.sample, stream_restart_samples);
      if (verdict == SampleVerdict::kJumpedAhead) {  // refused: not stepped, not even fed to the watchdog
        Inc(im.meas_rejected);
        return;
      }
      ctx.input_stamp_ns = m.rx_time_ns;
      no_meas_periods = 0;
      last_meas_ns = m.rx_time_ns ? m.rx_time_ns : rt::MonotonicNs();
      if (verdict == SampleVerdict::kNewStream) {
        Inc(im.sessions);
        streaming = true;
        link_lost = false;
        im.have_last = false;
      } else if (verdict == SampleVerdict::kJumpedBack) {  // the sender restarted faster than the watchdog
        trip(control::TripCause::kStaleMeasurements, static_cast<double>(last - m.sample), static_cast<double>(stream_restart_samples),
             "sample counter jump back");
        Inc(im.sessions);
        im.have_last = false;
      }
      // The board latched a trip of its own: mirror it, so the controller's state says why the
      // gates are off, and the operator reset (controller: gates 0 while it synchronises, then 1)
      // gives the board the GATE_ENABLE 0 -> 1 edge that re-arms it.
      if ((m.board_status & board::status::kTripLatched) && !ctrl.telemetry().trip.tripped()) {
        trip(control::TripCause::kBoardTrip, static_cast<double>(m.board_status), 0.0);
      }
      if (verdict == SampleVerdict::kRepeat) {
        // A repeated / slightly out-of-order sample (an LCM retransmission, a reordered frame, or a
        // board whose sample counter is stuck): answered again, but through the controller, which
        // holds its last outputs and counts it towards the stale-measurement trip (max_bad_samples
        // in a row: latched, gates off).
        Inc(im.duplicates);
        set_inputs(m);
        ctrl.Step(in, &out);
        if (ctx.safe_state) out = control::ControllerOutputs{};
        io::Command c = im.last_cmd;
        c.v_inv_ref_v = out.v_inv_ref_v;
        c.modulation = out.modulation;
        c.gates_enabled = out.gates_enabled;
        fe_->Write(c);
        im.last_cmd = c;  // after a trip, what is re-sent is the safe state
        publish_trip();
        return;
      }
      handle_resets(static_cast<std::int64_t>(m.sample));
      const double t = static_cast<double>(m.sample) * ts;
      if (im.setpoints) im.setpoints->Apply(t, ctrl, nullptr);
      SetpointRequest req;
      while (im.sp_q.TryPop(&req)) {
        SetpointAck a;
        a.seq = req.seq;
        a.sample = m.sample;
        a.chk = ctrl.SetSetpoint(req.sp);
        Inc(a.chk.ok() ? im.sp_accepted : im.sp_rejected);
        im.ack_q.TryPush(a);
      }
      set_inputs(m);
      ctrl.Step(in, &out);
      if (ctx.safe_state) {  // the overrun policy tripped: latch it in the controller too
        out = control::ControllerOutputs{};
        if (!ctrl.telemetry().trip.tripped()) {
          const double n = static_cast<double>(runner_->options().max_consecutive_overruns);
          trip(control::TripCause::kOverrun, n, n);
        }
      }
      publish_trip();
      io::Command c;
      c.sample = m.sample;
      c.v_inv_ref_v = out.v_inv_ref_v;
      c.modulation = out.modulation;
      c.gates_enabled = out.gates_enabled;
      fe_->Write(c);
      im.last_cmd = c;
      im.have_last = true;
      im.last_sample.store(static_cast<std::int64_t>(m.sample), std::memory_order_relaxed);
      im.last_t_s.store(m.t_s, std::memory_order_relaxed);
      ++im.samples;
      const bool want_live = live && (m.sample % static_cast<std::uint64_t>(decim) == 0);
      if (full || want_live) {
        ts_sample.m = m;
        ts_sample.out = out;
        ts_sample.tel = ctrl.telemetry();
        const std::int64_t ref = ctx.scheduled_ns ? ctx.scheduled_ns : m.rx_time_ns;
        ts_sample.wake_latency_ns = static_cast<std::int32_t>(std::min<std::int64_t>(ctx.wake_ns - ref, INT32_MAX));
        ts_sample.compute_ns = static_cast<std::int32_t>(rstats.last_compute_ns.load(std::memory_order_relaxed));
        ts_sample.overruns = rstats.overruns.load(std::memory_order_relaxed);
        ts_sample.full = full;
        ts_sample.live = want_live;
        ts_sample.full_seq = full ? full_seq++ : -1;
        ts_sample.live_seq = want_live ? live_seq++ : -1;
        // Lock-step runs on simulated time: rather than lose a sample when the service thread is
        // starved, wait (at most 1 s) for room; the plant simply waits for this command. The
        // wall-clock loop never waits: a full queue drops and counts.
        if (lockstep) {
          for (int i = 0; i < 50000 && im.telem_q->size() + 1 >= im.telem_q->capacity(); ++i) {
            const timespec pause{0, 20000};
            nanosleep(&pause, nullptr);
          }
        }
        im.telem_q->TryPush(ts_sample);
      }
      const io::FrontEndStats& fs = fe_->stats();
      im.fe_rx.store(fs.rx, std::memory_order_relaxed);
      im.fe_tx.store(fs.tx, std::memory_order_relaxed);
      im.fe_rx_dropped.store(fs.rx_dropped, std::memory_order_relaxed);
      im.fe_tx_dropped.store(fs.tx_dropped, std::memory_order_relaxed);
      im.fe_decode.store(fs.decode_errors, std::memory_order_relaxed);
      im.fe_gaps.store(fs.counter_gaps, std::memory_order_relaxed);
      im.fe_frags.store(fs.fragments_dropped, std::memory_order_relaxed);
      ctx.stop = ReachedEnd(im.samples, stop_after);
    }, on_timeout);
    if (opt_.on_rt_end) opt_.on_rt_end();
  });
  rt_thread.join();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const bool failed = exit == rt::RunExit::kStalled || (stop_after && im.samples < stop_after);
  SettleStopCause(exit, stop_after && im.samples >= stop_after);
  im.state = failed ? 4 : 3;
  im.rt_done = true;
  if (im.service.joinable()) im.service.join();

  FillSummary(exit, wall);
  return failed ? 1 : 0;
}

// One SVOC_STATUS_RT (service thread), unsigned.
void RtNode::FillStatus(svoc_lcm::status_t* st) {
  Impl& im = *impl_;
  *st = svoc_lcm::status_t{};
  st->utime = io::UtimeNow();
  st->seq = im.status_seq++;
  st->role = 1;
  const bool tripped = runner_->stats().tripped.load();
  st->state = tripped && im.state.load() == 1 ? std::int8_t{2} : im.state.load();
  st->degraded = static_cast<std::int32_t>(degraded_.load());
  st->clock = clock_->lock_step() ? 0 : 1;
  st->sample = im.last_sample.load();
  st->t_s = im.last_t_s.load();
  const auto& rs = runner_->stats();
  st->cycles = static_cast<std::int64_t>(rs.cycles.load());
  st->overruns = static_cast<std::int64_t>(rs.overruns.load());
  st->overruns_consecutive_max = static_cast<std::int32_t>(rs.max_consecutive_overruns.load());
  st->tripped = tripped;
  st->trip_cause = im.trip_cause.load();
  st->trip_phase = im.trip_phase.load();
  st->trip_value = im.trip_value.load();
  st->trip_limit = im.trip_limit.load();
  st->trip_sample = im.trip_sample.load();
  st->ctrl_mode = im.ctrl_mode.load();
  if (st->trip_cause != 0 && st->state == 1) st->state = 2;
  st->resets = static_cast<std::int64_t>(im.resets.load());
  st->meas_timeouts = static_cast<std::int64_t>(im.meas_timeouts.load());
  st->sessions = static_cast<std::int64_t>(im.sessions.load());
  if (im.log) {
    const LogWriterStats ls = im.log->stats();
    st->log_written = static_cast<std::int64_t>(ls.written);
    st->log_dropped = static_cast<std::int64_t>(ls.dropped());
    st->log_errors = static_cast<std::int64_t>(ls.errors);
  }
  st->stalls = static_cast<std::int64_t>(rs.stalls.load() + im.stale.load());
  st->rx = static_cast<std::int64_t>(im.fe_rx.load());
  st->tx = static_cast<std::int64_t>(im.fe_tx.load());
  st->rx_dropped = static_cast<std::int64_t>(im.fe_rx_dropped.load());
  st->tx_dropped = static_cast<std::int64_t>(im.fe_tx_dropped.load());
  st->decode_errors = static_cast<std::int64_t>(im.fe_decode.load());
  st->counter_gaps = static_cast<std::int64_t>(im.fe_gaps.load());
  st->duplicates = static_cast<std::int64_t>(im.duplicates.load());
  st->telemetry_dropped = static_cast<std::int64_t>(im.telem_q->dropped());
  st->setpoints_accepted = static_cast<std::int64_t>(im.sp_accepted.load());
  st->setpoints_rejected = static_cast<std::int64_t>(im.sp_rejected.load() + im.sp_rejected_queue.load());
  st->latency_p99_ns = static_cast<std::int32_t>(runner_->latency().PercentileNs(0.99));
  st->latency_max_ns = static_cast<std::int32_t>(std::min<std::int64_t>(runner_->latency().max_ns(), INT32_MAX));
  st->compute_p99_ns = static_cast<std::int32_t>(runner_->compute().PercentileNs(0.99));
  st->compute_max_ns = static_cast<std::int32_t>(std::min<std::int64_t>(runner_->compute().max_ns(), INT32_MAX));
  const rt::MemoryUse mu = rt::ReadMemoryUse();
  st->rss_kb = mu.rss_kb;
  st->rss_peak_kb = mu.rss_peak_kb;
  st->decode_errors += static_cast<std::int64_t>(im.ops_decode_errors.load());
  const security::AuthCounts ac = im.AuthCounts();
  st->auth_rejected_unauthenticated = static_cast<std::int64_t>(ac.unauthenticated);
  st->auth_rejected_bad_mac = static_cast<std::int64_t>(ac.bad_mac);
  st->auth_rejected_replayed = static_cast<std::int64_t>(ac.replayed);
  st->auth_rejected_stale = static_cast<std::int64_t>(ac.stale);
  st->lcm_fragments_dropped = static_cast<std::int64_t>(im.fe_frags.load() + (im.ops_rx ? im.ops_rx->stats().fragments_dropped : 0));
  st->meas_rejected = static_cast<std::int64_t>(im.meas_rejected.load());
  if (st->state >= 3) {
    st->stop_cause = stop_cause_.load();
    st->stop_signal = stop_signal_.load();
  }
}

// After the run (both threads joined): the summary.
void RtNode::FillSummary(rt::RunExit exit, double wall) {
  Impl& im = *impl_;
  const auto& rs = runner_->stats();
  const double ts = opt_.cp.ts_s;
  summary_.cycles = rs.cycles.load();
  summary_.samples = im.samples;
  summary_.duplicates = im.duplicates.load();
  summary_.stalls = rs.stalls.load() + im.stale.load();
  summary_.overruns = rs.overruns.load();
  summary_.telemetry_dropped = im.telem_q->dropped();
  summary_.setpoints_accepted = im.sp_accepted.load();
  summary_.setpoints_rejected = im.sp_rejected.load() + im.sp_rejected_queue.load();
  summary_.fe = fe_->stats();
  summary_.auth = im.AuthCounts();
  summary_.wall_s = wall;
  summary_.steps_per_s = wall > 0 ? static_cast<double>(im.samples) / wall : 0.0;
  summary_.realtime_factor = summary_.steps_per_s * ts;
  summary_.degraded = degraded_.load();
  summary_.tripped = rs.tripped.load();
  summary_.trip = im.ctrl->telemetry().trip;
  summary_.resets = im.resets.load();
  summary_.meas_timeouts = im.meas_timeouts.load();
  summary_.sessions = im.sessions.load();
  if (im.log) {
    im.log->Close();
    summary_.log = im.log->stats();
    summary_.logging = true;
  }
  summary_.exit = exit;
  summary_.meas_rejected = im.meas_rejected.load();
  summary_.fragments_dropped = summary_.fe.fragments_dropped + (im.ops_rx ? im.ops_rx->stats().fragments_dropped : 0);
  summary_.stop = static_cast<StopCause>(stop_cause_.load());
  summary_.stop_signal = stop_signal_.load();
  summary_.stop_detail = im.stop_detail;
  if (summary_.stop == StopCause::kPeerSilent) {
    summary_.stop_detail = "no measurement for " + std::to_string(opt_.rt.max_consecutive_stalls) + " waits of " +
                           std::to_string(opt_.rt.lockstep_timeout_ms) + " ms (the plant / board went silent)";
  } else if (summary_.stop == StopCause::kEnd) {
    summary_.stop_detail = std::to_string(im.samples) + " samples";
  } else if (summary_.stop == StopCause::kFailed) {
    summary_.stop_detail = "refused to drive hardware on a degraded run";
  }
}

// The loop stepped its last sample (stop_after; 0 = no limit): the run ends, and that is why.
bool RtNode::ReachedEnd(std::uint64_t samples, std::uint64_t stop_after) noexcept {
  if (stop_after == 0 || samples < stop_after) return false;
  RequestStop(StopCause::kEnd);
  return true;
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
