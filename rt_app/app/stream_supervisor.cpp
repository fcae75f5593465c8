#include "rt_app/app/stream_supervisor.hpp"

#include <algorithm>

#include "io_drivers/board/board_protocol.hpp"

namespace svoc::app {

TripRequest StreamSupervisor::Trip(control::TripCause cause, double value, double limit, const char* what) const noexcept {
  TripRequest t;
  t.cause = cause;
  t.value = value;
  t.limit = limit;
  t.what = what;
  t.sample = static_cast<std::uint64_t>(std::max<std::int64_t>(0, last_sample_));
  return t;
}

TripRequest StreamSupervisor::MeasurementTimeout(double elapsed_ms, double limit_ms) noexcept {
  link_lost_ = true;
  counters_.meas_timeouts.Inc();
  return Trip(control::TripCause::kMeasurementTimeout, elapsed_ms, limit_ms);
}

MeasurementDecision StreamSupervisor::OnMeasurement(const io::Measurement& m, std::int64_t now_ns,
                                                    bool controller_tripped) noexcept {
  MeasurementDecision d;
  const auto last = static_cast<std::uint64_t>(last_sample_);
  const SampleVerdict verdict = ClassifySample(!streaming_ || link_lost_, have_last_, last, m.sample, cfg_.stream_restart_samples);
  if (verdict == SampleVerdict::kJumpedAhead) {  // refused: not stepped, not even fed to the watchdog
    counters_.rejected.Inc();
    return d;
  }
  silent_periods_ = 0;
  last_meas_ns_ = m.rx_time_ns ? m.rx_time_ns : now_ns;
  if (verdict == SampleVerdict::kNewStream) {
    counters_.sessions.Inc();
    streaming_ = true;
    link_lost_ = false;
    have_last_ = false;
    d.new_stream = true;
  } else if (verdict == SampleVerdict::kJumpedBack) {  // the sender restarted faster than the watchdog
    d.trip = Trip(control::TripCause::kStaleMeasurements, static_cast<double>(last - m.sample),
                  static_cast<double>(cfg_.stream_restart_samples), "sample counter jump back");
    counters_.sessions.Inc();
    have_last_ = false;
    d.new_stream = true;
    controller_tripped = true;  // the trip above latches first
  }
  // The board latched a trip of its own: mirrored, so the controller's state says why the gates are
  // off, and the operator reset (controller: gates 0 while it synchronises, then 1) gives the board
  // the GATE_ENABLE 0 -> 1 edge that re-arms it.
  if ((m.board_status & board::status::kTripLatched) && !controller_tripped) {
    d.trip = Trip(control::TripCause::kBoardTrip, static_cast<double>(m.board_status), 0.0);
  }
  if (verdict == SampleVerdict::kRepeat) {
    // A repeated / slightly out-of-order sample (an LCM retransmission, a reordered frame, or a
    // board whose sample counter is stuck): answered again, but through the controller, which holds
    // its last outputs and counts it towards the stale-measurement trip.
    counters_.duplicates.Inc();
    d.action = MeasurementAction::kRepeat;
  } else {
    d.action = MeasurementAction::kStep;
  }
  return d;
}

TripRequest StreamSupervisor::OnSilence(std::int64_t now_ns) noexcept {
  if (!cfg_.lock_step) {
    counters_.stale.Inc();
    if (streaming_ && !link_lost_ && ++silent_periods_ >= cfg_.meas_timeout_periods) {
      const double period_ms = static_cast<double>(cfg_.period_ns) * 1e-6;
      return MeasurementTimeout(silent_periods_ * period_ms, cfg_.meas_timeout_periods * period_ms);
    }
    return {};
  }
  if (!streaming_ || link_lost_) return {};
  const std::int64_t elapsed = now_ns - last_meas_ns_;
  if (elapsed < cfg_.lockstep_meas_timeout_ns) return {};
  return MeasurementTimeout(static_cast<double>(elapsed) * 1e-6, static_cast<double>(cfg_.lockstep_meas_timeout_ns) * 1e-6);
}

ResetVerdict StreamSupervisor::JudgeReset(bool anything_tripped) const noexcept {
  if (link_lost_ || !streaming_) return ResetVerdict::kNoMeasurements;
  return anything_tripped ? ResetVerdict::kClear : ResetVerdict::kNothingTripped;
}

}  // namespace svoc::app
