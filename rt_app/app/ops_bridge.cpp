#include "rt_app/app/ops_bridge.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <thread>

#include <svoc_lcm/reset_ack_t.hpp>
#include <svoc_lcm/reset_t.hpp>
#include <svoc_lcm/setpoint_ack_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>

#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "rt_app/app/setpoint_msg.hpp"
#include "rt_app/control/protection.hpp"
#include "rt_app/control/setpoints.hpp"
#include "rt_app/security/run_end.hpp"
#include "rt_app/security/verified_message.hpp"

namespace svoc::app {
namespace ch = io::lcm_channels;

// The codes the messages carry are the LCM definitions' consts (lcm_types/*.lcm); the C++ enums that
// produce them must keep the same values.
using St = svoc_lcm::status_t;
using SpAck = svoc_lcm::setpoint_ack_t;
static_assert(static_cast<int>(control::SetpointError::kNotFinite) == SpAck::ERROR_NOT_FINITE &&
              static_cast<int>(control::SetpointError::kOverRating) == SpAck::ERROR_OVER_RATING);
static_assert(static_cast<int>(control::TripCause::kOvercurrent) == St::TRIP_OVERCURRENT &&
              static_cast<int>(control::TripCause::kDcUndervoltage) == St::TRIP_DC_UNDERVOLTAGE &&
              static_cast<int>(control::TripCause::kDcOvervoltage) == St::TRIP_DC_OVERVOLTAGE &&
              static_cast<int>(control::TripCause::kPccOvervoltage) == St::TRIP_PCC_OVERVOLTAGE &&
              static_cast<int>(control::TripCause::kLossOfSync) == St::TRIP_LOSS_OF_SYNC &&
              static_cast<int>(control::TripCause::kStaleMeasurements) == St::TRIP_STALE_MEASUREMENTS &&
              static_cast<int>(control::TripCause::kMeasurementTimeout) == St::TRIP_MEASUREMENT_TIMEOUT &&
              static_cast<int>(control::TripCause::kOverrun) == St::TRIP_OVERRUN &&
              static_cast<int>(control::TripCause::kBoardTrip) == St::TRIP_BOARD &&
              static_cast<int>(control::kLastTripCause) == St::TRIP_FREQUENCY_OUT_OF_RANGE);
static_assert(static_cast<int>(StopCause::kEnd) == St::STOP_END && static_cast<int>(StopCause::kPeer) == St::STOP_PEER_ENDED &&
              static_cast<int>(StopCause::kSignal) == St::STOP_SIGNAL &&
              static_cast<int>(StopCause::kPeerSilent) == St::STOP_PEER_SILENT &&
              static_cast<int>(StopCause::kFailed) == St::STOP_FAILURE);

void FillTelemetry(const TelemetrySample& s, std::int64_t seq, std::int64_t dropped, std::int64_t utime,
                   svoc_lcm::telemetry_t* o) {
  auto cpx = [](const control::Complex& z, double* d) {
    d[0] = z.real();
    d[1] = z.imag();
  };
  o->utime = utime;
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

void FillStatus(const NodeSnapshot& s, std::int64_t seq, std::int64_t utime, svoc_lcm::status_t* st) {
  *st = svoc_lcm::status_t{};
  st->utime = utime;
  st->seq = seq;
  st->role = svoc_lcm::status_t::ROLE_RT;
  st->state = s.runner_tripped && s.state == svoc_lcm::status_t::STATE_RUNNING ? svoc_lcm::status_t::STATE_SAFE : s.state;
  st->degraded = static_cast<std::int32_t>(s.degraded);
  st->clock = s.lock_step ? svoc_lcm::status_t::CLOCK_LOCKSTEP : svoc_lcm::status_t::CLOCK_WALLCLOCK;
  st->sample = s.sample;
  st->t_s = s.t_s;
  st->cycles = static_cast<std::int64_t>(s.cycles);
  st->overruns = static_cast<std::int64_t>(s.overruns);
  st->overruns_consecutive_max = static_cast<std::int32_t>(s.overruns_consecutive_max);
  st->tripped = s.runner_tripped;
  st->trip_cause = static_cast<std::int8_t>(s.trip.cause);
  st->trip_phase = static_cast<std::int8_t>(s.trip.phase);
  st->trip_value = s.trip.value;
  st->trip_limit = s.trip.limit;
  st->trip_sample = static_cast<std::int64_t>(s.trip.sample);
  st->ctrl_mode = s.ctrl_mode;
  if (st->trip_cause != svoc_lcm::status_t::TRIP_NONE && st->state == svoc_lcm::status_t::STATE_RUNNING) st->state = svoc_lcm::status_t::STATE_SAFE;
  st->resets = static_cast<std::int64_t>(s.resets);
  st->meas_timeouts = static_cast<std::int64_t>(s.meas_timeouts);
  st->sessions = static_cast<std::int64_t>(s.sessions);
  if (s.logging) {
    st->log_written = static_cast<std::int64_t>(s.log.written);
    st->log_dropped = static_cast<std::int64_t>(s.log.dropped());
    st->log_errors = static_cast<std::int64_t>(s.log.errors);
  }
  st->stalls = static_cast<std::int64_t>(s.stalls);
  st->rx = static_cast<std::int64_t>(s.fe.rx);
  st->tx = static_cast<std::int64_t>(s.fe.tx);
  st->rx_dropped = static_cast<std::int64_t>(s.fe.rx_dropped);
  st->tx_dropped = static_cast<std::int64_t>(s.fe.tx_dropped);
  st->decode_errors = static_cast<std::int64_t>(s.fe.decode_errors + s.ops_decode_errors);
  st->counter_gaps = static_cast<std::int64_t>(s.fe.counter_gaps);
  st->duplicates = static_cast<std::int64_t>(s.duplicates);
  st->telemetry_dropped = static_cast<std::int64_t>(s.telemetry_dropped);
  st->setpoints_accepted = static_cast<std::int64_t>(s.setpoints_accepted);
  st->setpoints_rejected = static_cast<std::int64_t>(s.setpoints_rejected);
  st->latency_p99_ns = s.latency_p99_ns;
  st->latency_max_ns = s.latency_max_ns;
  st->compute_p99_ns = s.compute_p99_ns;
  st->compute_max_ns = s.compute_max_ns;
  st->rss_kb = s.mem.rss_kb;
  st->rss_peak_kb = s.mem.rss_peak_kb;
  st->auth_rejected_unauthenticated = static_cast<std::int64_t>(s.auth.unauthenticated);
  st->auth_rejected_bad_mac = static_cast<std::int64_t>(s.auth.bad_mac);
  st->auth_rejected_replayed = static_cast<std::int64_t>(s.auth.replayed);
  st->auth_rejected_stale = static_cast<std::int64_t>(s.auth.stale);
  st->lcm_fragments_dropped = static_cast<std::int64_t>(s.fe.fragments_dropped + s.ops_fragments_dropped);
  st->meas_rejected = static_cast<std::int64_t>(s.meas_rejected);
  if (st->state >= 3) {
    st->stop_cause = s.stop_cause;
    st->stop_signal = s.stop_signal;
  }
}

void TelemetryBatcher::Add(const TelemetrySample& s, std::int64_t dropped) {
  FillTelemetry(s, s.full_seq, dropped, io::UtimeNow(), &batch_->samples[batch_->count++]);
  if (batch_->count == kBatch) Flush();
}

void TelemetryBatcher::Flush() {
  if (batch_->count == 0) return;
  batch_->utime = io::UtimeNow();
  batch_->seq = seq_++;
  batch_->first_sample = batch_->samples[0].sample;
  if (!publish_(*batch_)) ++publish_errors_;
  batch_->count = 0;
  idle_polls_ = 0;
}

OpsBridge::OpsBridge(const OpsBridgeOptions& o, lcm::LCM& ops, io::UdpmReceiver* rx, security::Verifier* verifier,
                     security::Signer* signer, LogWriter* log, NodeShared& shared, std::function<NodeSnapshot()> snapshot,
                     std::function<bool()> request_peer_stop)
    : o_(o), ops_(&ops), rx_(rx), verifier_(verifier), signer_(signer), log_(log), sh_(&shared),
      snapshot_(std::move(snapshot)), request_peer_stop_(std::move(request_peer_stop)),
      batcher_([this](const svoc_lcm::telemetry_batch_t& b) {
        const bool ok = ops_->publish(o_.ch.telemetry_full.c_str(), &b) == 0;
        Log(o_.ch.telemetry_full.c_str(), b);
        return ok;
      }) {}

void OpsBridge::Subscribe() {
  if (!rx_) return;
  rx_->Subscribe(o_.ch.setpoint.c_str(), [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnSetpoint(d, n, c); });
  rx_->Subscribe(o_.ch.reset.c_str(), [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnReset(d, n, c); });
  if (o_.plant_status) {
    rx_->Subscribe(o_.ch.status_plant.c_str(), [this](const std::uint8_t* d, std::size_t n, std::string_view c) { OnPlantStatus(d, n, c); });
  }
}

// SVOC_STATUS_PLANT (_k): only a trusted announcement of the end of the plant's run does anything,
// and (own channel of a microgrid inverter) a plant that keeps failing this key before the first sample.
void OpsBridge::OnPlantStatus(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  const PeerStatus p = JudgePeerStatus(verifier_, channel, data, size);
  if (!p.Trusted()) {
    if (!p.decoded) Inc(sh_->ops_decode_errors);
    if (p.auth != security::Reason::kOk) {
      auth_log_.Print(security::DescribeRejection("svoc-rt", "status", p.decoded, std::string(channel), p.auth, data, size,
                                                  p.decoded ? p.st.seq : -1, "ignored"));
      JudgePlantKey(p.auth);
    }
    return;
  }
  plant_trusted_ = true;
  if (p.Ended(svoc_lcm::status_t::ROLE_PLANT)) {
    const std::string why = p.Describe("svoc-plant");
    if (request_peer_stop_()) stop_detail_ = why;
  }
}

void OpsBridge::JudgePlantKey(security::Reason r) {
  const bool own_channel = o_.ch.status_plant != ch::kStatusPlant;
  if (!own_channel || plant_trusted_ || sh_->last_sample.load() >= 0) return;
  if (r != security::Reason::kBadMac && r != security::Reason::kUnauthenticated) return;
  if (++plant_key_rejections_ != kKeyMismatchStatuses) return;
  const std::string inverter = "inverter " + o_.ch.status_plant.substr(o_.ch.status_plant.rfind('_') + 1);
  const std::string why = "svoc-plant's status on " + o_.ch.status_plant + " fails this " + inverter + "'s key (" +
                          security::ReasonName(r) + ", " + std::to_string(kKeyMismatchStatuses) +
                          " times, none verified; key file " + (o_.key_file.empty() ? "none" : o_.key_file) +
                          "): svoc-plant holds another key for " + inverter + "; refused before the first sample";
  std::fprintf(stderr, "svoc-rt: %s\n", why.c_str());
  if (request_peer_stop_()) stop_detail_ = why;
}

// SVOC_RESET: authenticated like a setpoint (a forged reset would clear a protection trip), then
// queued for the RT thread, which judges it (control_cycle.hpp) and acks it.
void OpsBridge::OnReset(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  auto ack_error = [this](std::int64_t seq, std::int8_t error) {
    svoc_lcm::reset_ack_t ack{};
    ack.utime = io::UtimeNow();
    ack.seq = seq;
    ack.sample = -1;
    ack.error = error;
    ops_->publish(o_.ch.reset_ack.c_str(), &ack);
  };
  HandleVerified<svoc_lcm::reset_t>(verifier_, auth_log_, {"svoc-rt", "reset", "nothing cleared"}, channel, data, size,
                                    &sh_->ops_decode_errors, ack_error, [&](const svoc_lcm::reset_t& msg) {
                                      if (!sh_->reset_q.TryPush(ResetRequest{msg.seq})) ack_error(msg.seq, 3);
                                    });
}

// SVOC_SETPOINT: authenticated, decoded, queued for the RT thread (Controller::SetSetpoint
// validates it there). A rejected one is acked with the reason and never reaches the controller.
void OpsBridge::OnSetpoint(const std::uint8_t* data, std::size_t size, std::string_view channel) {
  HandleVerified<svoc_lcm::setpoint_t>(
      verifier_, auth_log_, {"svoc-rt", "setpoint", "nothing applied"}, channel, data, size, &sh_->ops_decode_errors,
      [this](std::int64_t seq, std::int8_t error) {
        svoc_lcm::setpoint_ack_t ack{};
        ack.utime = io::UtimeNow();
        ack.seq = seq;
        ack.sample = sh_->last_sample.load();
        ack.accepted = false;
        ack.error = error;
        ack.phase = -1;
        ops_->publish(o_.ch.setpoint_ack.c_str(), &ack);
      },
      [this](const svoc_lcm::setpoint_t& msg) {
        SetpointRequest req;
        req.seq = msg.seq;
        req.sp = SetpointFromLcm(msg);
        if (sh_->sp_q.TryPush(req)) return;
        Inc(sh_->sp_rejected_queue);
        svoc_lcm::setpoint_ack_t ack{};
        ack.utime = io::UtimeNow();
        ack.seq = req.seq;
        ack.error = svoc_lcm::setpoint_ack_t::ERROR_QUEUE_FULL;
        ack.phase = -1;
        ops_->publish(o_.ch.setpoint_ack.c_str(), &ack);
      });
}

void OpsBridge::PublishStatus() {
  const NodeSnapshot s = snapshot_();
  FillStatus(s, status_seq_++, io::UtimeNow(), &st_);
  if (signer_) signer_->Sign(o_.ch.status_rt.c_str(), &st_);
  ops_->publish(o_.ch.status_rt.c_str(), &st_);
  Log(o_.ch.status_rt.c_str(), st_);
  if (st_.trip_cause == printed_cause_) return;
  printed_cause_ = st_.trip_cause;
  if (st_.trip_cause != 0) std::fprintf(stderr, "svoc-rt: TRIPPED: %s\n", control::Describe(s.trip).c_str());
}

void OpsBridge::DrainResetAcks() {
  ResetAck ra;
  while (sh_->reset_ack_q.TryPop(&ra)) {
    svoc_lcm::reset_ack_t ack{};
    ack.utime = io::UtimeNow();
    ack.seq = ra.seq;
    ack.sample = ra.sample;
    ack.accepted = ra.accepted;
    ack.error = ra.error;
    ack.cleared_cause = ra.cleared;
    ops_->publish(o_.ch.reset_ack.c_str(), &ack);
    if (o_.quiet) continue;
    if (ra.accepted) {
      std::fprintf(stderr, "svoc-rt: operator reset seq %lld at sample %lld cleared the %s trip; synchronising\n",
                   static_cast<long long>(ra.seq), static_cast<long long>(ra.sample),
                   control::TripCauseName(static_cast<control::TripCause>(ra.cleared)));
    } else {
      std::fprintf(stderr, "svoc-rt: operator reset seq %lld: nothing was tripped\n", static_cast<long long>(ra.seq));
    }
  }
}

void OpsBridge::DrainSetpointAcks() {
  SetpointAck a;
  while (sh_->ack_q.TryPop(&a)) {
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
    ops_->publish(o_.ch.setpoint_ack.c_str(), &ack);
    if (!a.chk.ok() && !o_.quiet) {
      std::fprintf(stderr, "svoc-rt: setpoint seq %lld rejected at sample %llu: %s\n", static_cast<long long>(a.seq),
                   static_cast<unsigned long long>(a.sample), control::Describe(a.chk).c_str());
    }
  }
}

void OpsBridge::Drain() {
  TelemetrySample s;
  while (sh_->telem_q->TryPop(&s)) {
    const auto dropped = static_cast<std::int64_t>(sh_->telem_q->dropped());
    if (s.full) batcher_.Add(s, dropped);
    if (s.live) {
      FillTelemetry(s, s.live_seq, dropped, io::UtimeNow(), &tm_);
      ops_->publish(o_.ch.telemetry.c_str(), &tm_);
    }
  }
  DrainResetAcks();
  DrainSetpointAcks();
}

void OpsBridge::Run() {
  const auto period = std::chrono::duration<double>(1.0 / o_.status_hz);
  auto next_status = std::chrono::steady_clock::now();
  while (!sh_->rt_done.load()) {
    if (rx_) {
      rx_->Wait(1);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    Drain();
    batcher_.Poll();  // a slow run: hold samples <= ~50 ms
    if (std::chrono::steady_clock::now() >= next_status) {
      PublishStatus();
      next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    }
  }
  Drain();
  batcher_.Flush();
  for (int i = 0; i < 3; ++i) PublishStatus();  // final: state finished / failed, why (repeated: udp)
  if (batcher_.publish_errors()) {
    std::fprintf(stderr, "svoc-rt: %llu telemetry publishes failed\n", static_cast<unsigned long long>(batcher_.publish_errors()));
  }
}

}  // namespace svoc::app
