#include "rt_app/app/control_cycle.hpp"

#include <time.h>

#include <algorithm>

#include <svoc_lcm/reset_ack_t.hpp>
#include <climits>

#include "rt_app/sim/setpoint_player.hpp"

namespace svoc::app {

void ControlCycle::SetInputs(const io::Measurement& m) noexcept {
  in_.sample = m.sample;
  in_.t_s = m.t_s;
  in_.v_pcc_v = m.v_pcc_v;
  in_.i_inv_a = m.i_inv_a;
  in_.v_grid_v = m.v_grid_v;
  in_.v_dc_v = m.v_dc_v;
  in_.grid_breaker_closed = (m.board_status & io::plant_status::kGridBreakerOpen) == 0;
}

// Latched in the controller (ignored if it already tripped: the first cause is kept); from now on
// what is re-sent is the safe state.
void ControlCycle::Trip(const TripRequest& t) noexcept {
  ctrl_->TripExternal(t.Info());
  last_cmd_.v_inv_ref_v = {0.0, 0.0, 0.0};
  last_cmd_.modulation = {0.0, 0.0, 0.0};
  last_cmd_.gates_enabled = false;
  sh_->trip.Publish(ctrl_->telemetry());
}

void ControlCycle::Send(const io::Command& c) noexcept {
  fe_->Write(c);
  last_cmd_ = c;
}

// reset_t: clears the controller's latched trip and re-arms the overrun policy, if the supervisor
// allows it (a stream is up) and something is tripped.
void ControlCycle::HandleResets(std::int64_t sample) noexcept {
  ResetRequest rr;
  while (sh_->reset_q.TryPop(&rr)) {
    ResetAck a;
    a.seq = rr.seq;
    a.sample = sample;
    const control::TripCause cause = ctrl_->telemetry().trip.cause;
    const bool tripped = cause != control::TripCause::kNone || runner_->stats().tripped.load(std::memory_order_relaxed);
    switch (sup_.JudgeReset(tripped)) {
      case ResetVerdict::kNoMeasurements: a.error = svoc_lcm::reset_ack_t::ERROR_NO_MEASUREMENTS; break;
      case ResetVerdict::kNothingTripped: a.error = svoc_lcm::reset_ack_t::ERROR_NOTHING_TRIPPED; break;
      case ResetVerdict::kClear:
        ctrl_->ResetTrip();
        runner_->Rearm();
        a.accepted = true;
        a.cleared = static_cast<std::int8_t>(cause);
        Inc(sh_->resets);
        sh_->trip.Publish(ctrl_->telemetry());
        break;
    }
    sh_->reset_ack_q.TryPush(a);
  }
}

void ControlCycle::OnSilence() noexcept {
  HandleResets(-1);
  const TripRequest t = sup_.OnSilence(clock_->NowNs());
  if (t.any()) Trip(t);
}

void ControlCycle::OnTimeout() noexcept { OnSilence(); }

void ControlCycle::OnCycle(rt::CycleContext& ctx) noexcept {
  io::Measurement m;
  if (!fe_->Read(&m)) {  // wall clock: no fresh measurement this period
    if (!cfg_.lockstep) {
      OnSilence();
      if (sup_.has_last()) fe_->Write(last_cmd_);
    }
    return;
  }
  const MeasurementDecision d = sup_.OnMeasurement(m, clock_->NowNs(), ctrl_->telemetry().trip.tripped());
  if (d.action == MeasurementAction::kRefuse) return;
  ctx.input_stamp_ns = m.rx_time_ns;
  if (d.trip.any()) Trip(d.trip);
  if (d.action == MeasurementAction::kRepeat) return Repeat(m, ctx);
  if (m.sample < cfg_.start_sample) return Idle(m, ctx);
  Step(m, ctx);
}

// Answered again through the controller, which holds its last outputs and counts the sample towards
// its stale-measurement trip (max_bad_samples in a row: latched, gates off).
void ControlCycle::Repeat(const io::Measurement& m, const rt::CycleContext& ctx) noexcept {
  SetInputs(m);
  ctrl_->Step(in_, &out_);
  if (ctx.safe_state) out_ = control::ControllerOutputs{};
  io::Command c = last_cmd_;
  c.v_inv_ref_v = out_.v_inv_ref_v;
  c.modulation = out_.modulation;
  c.gates_enabled = out_.gates_enabled;
  Send(c);  // after a trip, what is re-sent is the safe state
  sh_->trip.Publish(ctrl_->telemetry());
}

void ControlCycle::ApplySetpoints(std::uint64_t sample) noexcept {
  const double t = static_cast<double>(sample) * cfg_.ts_s;
  if (setpoints_) setpoints_->Apply(t, *ctrl_, nullptr);
  SetpointRequest req;
  while (sh_->sp_q.TryPop(&req)) {
    SetpointAck a;
    a.seq = req.seq;
    a.sample = sample;
    a.chk = ctrl_->SetSetpoint(req.sp);
    Inc(a.chk.ok() ? sh_->sp_accepted : sh_->sp_rejected);
    sh_->ack_q.TryPush(a);
  }
}

void ControlCycle::Step(const io::Measurement& m, rt::CycleContext& ctx) noexcept {
  HandleResets(static_cast<std::int64_t>(m.sample));
  ApplySetpoints(m.sample);
  SetInputs(m);
  if (cfg_.microgrid) ctrl_->SetResync((m.board_status & io::plant_status::kResyncRequest) != 0);
  ctrl_->Step(in_, &out_);
  if (ctx.safe_state) {  // the overrun policy tripped: latch it in the controller too
    out_ = control::ControllerOutputs{};
    if (!ctrl_->telemetry().trip.tripped()) {
      TripRequest t;
      t.cause = control::TripCause::kOverrun;
      t.value = t.limit = static_cast<double>(runner_->options().max_consecutive_overruns);
      t.sample = static_cast<std::uint64_t>(std::max<std::int64_t>(0, sup_.last_sample()));
      Trip(t);
    }
  }
  sh_->trip.Publish(ctrl_->telemetry());
  io::Command c;
  c.sample = m.sample;
  c.v_inv_ref_v = out_.v_inv_ref_v;
  c.modulation = out_.modulation;
  c.gates_enabled = out_.gates_enabled;
  Finish(c, m, ctx);
}

// Before the inverter's start: the gates stay off and the controller is not stepped (nor are the
// scenario's setpoints applied: at its start it catches up with every event due, as in process).
void ControlCycle::Idle(const io::Measurement& m, rt::CycleContext& ctx) noexcept {
  out_ = control::ControllerOutputs{};
  io::Command c;
  c.sample = m.sample;
  Finish(c, m, ctx);
}

// The stepped sample's command, the end of the run, counters and telemetry.
void ControlCycle::Finish(const io::Command& c, const io::Measurement& m, rt::CycleContext& ctx) noexcept {
  const bool last = cfg_.stop_after != 0 && samples_ + 1 >= cfg_.stop_after;  // this sample ends the run
  if (last && end_hook_) end_hook_(end_arg_);
  Send(c);
  sup_.OnStepped(m.sample);
  sh_->last_sample.store(static_cast<std::int64_t>(m.sample), std::memory_order_relaxed);
  sh_->last_t_s.store(m.t_s, std::memory_order_relaxed);
  ++samples_;
  PushTelemetry(m, ctx);
  sh_->fe.Store(fe_->stats());
  ctx.stop = last;
}

void ControlCycle::PushTelemetry(const io::Measurement& m, const rt::CycleContext& ctx) noexcept {
  const bool full = cfg_.telemetry_full;
  const bool want_live = cfg_.telemetry_live && (m.sample % static_cast<std::uint64_t>(cfg_.telemetry_decimate) == 0);
  if (!full && !want_live) return;
  const rt::RunnerStats& rs = runner_->stats();
  TelemetrySample& s = ts_sample_;
  s.m = m;
  s.out = out_;
  s.tel = ctrl_->telemetry();
  const std::int64_t ref = ctx.scheduled_ns ? ctx.scheduled_ns : m.rx_time_ns;
  s.wake_latency_ns = static_cast<std::int32_t>(std::min<std::int64_t>(ctx.wake_ns - ref, INT32_MAX));
  s.compute_ns = static_cast<std::int32_t>(rs.last_compute_ns.load(std::memory_order_relaxed));
  s.overruns = rs.overruns.load(std::memory_order_relaxed);
  s.full = full;
  s.live = want_live;
  s.full_seq = full ? full_seq_++ : -1;
  s.live_seq = want_live ? live_seq_++ : -1;
  // Lock-step runs on simulated time: rather than lose a sample when the service thread is starved,
  // wait (at most 1 s) for room; the plant simply waits for this command. The wall-clock loop never
  // waits: a full queue drops and counts.
  if (cfg_.lockstep) {
    for (int i = 0; i < 50000 && sh_->telem_q->size() + 1 >= sh_->telem_q->capacity(); ++i) {
      const timespec pause{0, 20000};
      nanosleep(&pause, nullptr);
    }
  }
  sh_->telem_q->TryPush(s);
}

}  // namespace svoc::app
