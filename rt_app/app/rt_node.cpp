#include "app/rt_node.hpp"
#include "app/setpoint_msg.hpp"

#include <poll.h>
#include <pthread.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <lcm/eventlog.h>
#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/setpoint_ack_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>
#include <svoc_lcm/status_t.hpp>
#include <ctime>
#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "runtime/spsc_queue.hpp"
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
  std::unique_ptr<lcm::LCM> ops;
  std::thread service;
  std::atomic<bool> rt_done{false};
  std::atomic<std::int8_t> state{0};  // status_t.state
  // RT-thread counters (single writer), read by the service thread.
  std::atomic<std::int64_t> last_sample{-1};
  std::atomic<double> last_t_s{0.0};
  std::atomic<std::uint64_t> duplicates{0}, stale{0}, sp_accepted{0}, sp_rejected{0};
  std::atomic<std::uint64_t> fe_rx{0}, fe_tx{0}, fe_rx_dropped{0}, fe_tx_dropped{0}, fe_decode{0}, fe_gaps{0};
  std::atomic<std::uint64_t> sp_rejected_queue{0};  // service thread
  // RT-thread state.
  bool have_last = false;
  io::Command last_cmd{};
  std::uint64_t samples = 0;
  std::int64_t status_seq = 0;
  lcm_eventlog_t* log = nullptr;
  std::int64_t log_events = 0;
  std::vector<std::uint8_t> log_buf;
  template <typename M>
  void Log(const char* channel, const M& msg) {
    if (!log) return;
    const int n = msg.getEncodedSize();
    if (log_buf.size() < static_cast<std::size_t>(n)) log_buf.resize(static_cast<std::size_t>(n));
    msg.encode(log_buf.data(), 0, n);
    lcm_eventlog_event_t ev{};
    ev.eventnum = log_events++;
    ev.timestamp = io::UtimeNow();
    ev.channellen = static_cast<std::int32_t>(std::strlen(channel));
    ev.datalen = n;
    ev.channel = const_cast<char*>(channel);
    ev.data = log_buf.data();
    lcm_eventlog_write_event(log, &ev);
  }
};

RtNode::RtNode(RtNodeOptions o, io::FrontEnd& fe) : opt_(std::move(o)), fe_(&fe), impl_(std::make_unique<Impl>()) {}

RtNode::~RtNode() {
  stop_ = true;
  impl_->rt_done = true;
  if (impl_->service.joinable()) impl_->service.join();
  if (impl_->log) lcm_eventlog_destroy(impl_->log);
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
    impl_->log = lcm_eventlog_create(opt_.log_path.c_str(), "w");
    if (!impl_->log) {
      if (error) *error = opt_.log_path + ": cannot write the LCM log";
      return false;
    }
    impl_->log_buf.resize(1 << 16);
  }
  if (!opt_.ops_url.empty()) {
    impl_->ops = std::make_unique<lcm::LCM>(opt_.ops_url);
    if (!impl_->ops->good()) {
      if (error) *error = "LCM: cannot open the ops bus " + opt_.ops_url + " (run under scripts/netns.sh?)";
      return false;
    }
    Impl* im = impl_.get();
    impl_->ops->subscribeFunction(
        ch::kSetpoint,
        +[](const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::setpoint_t* msg, Impl* self) {
          SetpointRequest r;
          r.seq = msg->seq;
          r.sp = SetpointFromLcm(*msg);
          if (!self->sp_q.TryPush(r)) {
            SetpointAck a;
            a.seq = r.seq;
            a.queue_full = true;
            Inc(self->sp_rejected_queue);
            svoc_lcm::setpoint_ack_t ack{};
            ack.utime = io::UtimeNow();
            ack.seq = a.seq;
            ack.error = 3;
            ack.phase = -1;
            self->ops->publish(ch::kSetpointAck, &ack);
          }
        },
        im);
    impl_->ops->subscribeFunction(
        ch::kStatusPlant,
        +[](const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* msg, std::atomic<bool>* stop) {
          if (msg->state == 3 || msg->state == 4) stop->store(true);  // plant finished / failed
        },
        &stop_);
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
      pollfd fd{im.ops->getFileno(), POLLIN, 0};
      auto publish_status = [&] {
        st = svoc_lcm::status_t{};
        st.utime = io::UtimeNow();
        st.seq = im.status_seq++;
        st.role = 1;
        const bool tripped = runner_->stats().tripped.load();
        st.state = tripped && im.state.load() == 1 ? std::int8_t{2} : im.state.load();
        st.degraded = static_cast<std::int32_t>(degraded_.load());
        st.clock = clock_->lock_step() ? 0 : 1;
        st.sample = im.last_sample.load();
        st.t_s = im.last_t_s.load();
        const auto& rs = runner_->stats();
        st.cycles = static_cast<std::int64_t>(rs.cycles.load());
        st.overruns = static_cast<std::int64_t>(rs.overruns.load());
        st.overruns_consecutive_max = static_cast<std::int32_t>(rs.max_consecutive_overruns.load());
        st.tripped = tripped;
        st.stalls = static_cast<std::int64_t>(rs.stalls.load() + im.stale.load());
        st.rx = static_cast<std::int64_t>(im.fe_rx.load());
        st.tx = static_cast<std::int64_t>(im.fe_tx.load());
        st.rx_dropped = static_cast<std::int64_t>(im.fe_rx_dropped.load());
        st.tx_dropped = static_cast<std::int64_t>(im.fe_tx_dropped.load());
        st.decode_errors = static_cast<std::int64_t>(im.fe_decode.load());
        st.counter_gaps = static_cast<std::int64_t>(im.fe_gaps.load());
        st.duplicates = static_cast<std::int64_t>(im.duplicates.load());
        st.telemetry_dropped = static_cast<std::int64_t>(im.telem_q->dropped());
        st.setpoints_accepted = static_cast<std::int64_t>(im.sp_accepted.load());
        st.setpoints_rejected = static_cast<std::int64_t>(im.sp_rejected.load() + im.sp_rejected_queue.load());
        st.latency_p99_ns = static_cast<std::int32_t>(runner_->latency().PercentileNs(0.99));
        st.latency_max_ns = static_cast<std::int32_t>(std::min<std::int64_t>(runner_->latency().max_ns(), INT32_MAX));
        st.compute_p99_ns = static_cast<std::int32_t>(runner_->compute().PercentileNs(0.99));
        st.compute_max_ns = static_cast<std::int32_t>(std::min<std::int64_t>(runner_->compute().max_ns(), INT32_MAX));
        const rt::MemoryUse mu = rt::ReadMemoryUse();
        st.rss_kb = mu.rss_kb;
        st.rss_peak_kb = mu.rss_peak_kb;
        im.ops->publish(ch::kStatusRt, &st);
        im.Log(ch::kStatusRt, st);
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
        if (::poll(&fd, 1, 1) > 0) im.ops->handle();
        drain();
        if (batch->count && ++idle_polls > 50) flush();  // a slow run: hold samples <= ~50 ms
        if (std::chrono::steady_clock::now() >= next_status) {
          publish_status();
          next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        }
      }
      drain();
      flush();
      publish_status();  // final: state finished / failed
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
    if (opt_.hardware && degraded_.load() != 0 && !opt_.rt.accept_degraded) {
      std::fprintf(stderr, "svoc-rt: REFUSING to drive hardware on a degraded run (%s); set [rt] accept_degraded = true to override\n",
                   rt::DescribeDegraded(degraded_.load()).c_str());
      exit = rt::RunExit::kStalled;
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
    exit = runner_->Run([&](rt::CycleContext& ctx) noexcept {
      io::Measurement m;
      if (!fe_->Read(&m)) {  // wall clock: no fresh measurement this period
        if (!lockstep) {
          Inc(im.stale);
          if (im.have_last) fe_->Write(im.last_cmd);
        }
        return;
      }
      ctx.input_stamp_ns = m.rx_time_ns;
      if (im.have_last && m.sample <= static_cast<std::uint64_t>(im.last_sample.load(std::memory_order_relaxed))) {
        Inc(im.duplicates);  // retransmission: answer again, do not step
        fe_->Write(im.last_cmd);
        return;
      }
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
      in.sample = m.sample;
      in.t_s = m.t_s;
      in.v_pcc_v = m.v_pcc_v;
      in.i_inv_a = m.i_inv_a;
      in.v_grid_v = m.v_grid_v;
      in.v_dc_v = m.v_dc_v;
      ctrl.Step(in, &out);
      if (ctx.safe_state) out = control::ControllerOutputs{};  // tripped: gates off, zero reference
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
      if (stop_after && im.samples >= stop_after) ctx.stop = true;
    });
    if (opt_.on_rt_end) opt_.on_rt_end();
  });
  rt_thread.join();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const auto& rs = runner_->stats();
  const bool failed = exit == rt::RunExit::kStalled || (stop_after && im.samples < stop_after);
  im.state = failed ? 4 : 3;
  im.rt_done = true;
  if (im.service.joinable()) im.service.join();

  summary_.cycles = rs.cycles.load();
  summary_.samples = im.samples;
  summary_.duplicates = im.duplicates.load();
  summary_.stalls = rs.stalls.load() + im.stale.load();
  summary_.overruns = rs.overruns.load();
  summary_.telemetry_dropped = im.telem_q->dropped();
  summary_.setpoints_accepted = im.sp_accepted.load();
  summary_.setpoints_rejected = im.sp_rejected.load() + im.sp_rejected_queue.load();
  summary_.fe = fe_->stats();
  summary_.wall_s = wall;
  summary_.steps_per_s = wall > 0 ? static_cast<double>(im.samples) / wall : 0.0;
  summary_.realtime_factor = summary_.steps_per_s * ts;
  summary_.degraded = degraded_.load();
  summary_.tripped = rs.tripped.load();
  summary_.exit = exit;
  return failed ? 1 : 0;
}

}  // namespace svoc::app
