// svoc-rt's measurement-stream supervisor (docs/HIL.md "Measurement watchdog and streams"): the
// process-level safety logic between the front end and the controller, apart from threads, LCM and
// clocks. It is told what happened and when (OnMeasurement / OnSilence with the time from the node's
// clock) and answers what the control cycle must do; the cycle carries it out (steps or holds the
// controller, latches the trips it asks for). Pure: no threads, no allocation, no clock of its own,
// noexcept: real-time safe, and every rule below is unit-tested on a fake clock.
//
//   * Sessions. The first measurement of a stream (at start, or after the watchdog declared the
//     stream lost) starts a new one (sessions + 1). A new stream after a trip stays in the safe
//     state: the trip is the controller's, latched until an operator reset.
//   * Watchdog. Armed by the first measurement of a stream. Wall clock: meas_timeout_periods
//     periods in a row without a fresh measurement; lock-step: lockstep_meas_timeout of time
//     without one -> "measurement timeout" trip, the stream is lost.
//   * Counter jump back by more than stream_restart_samples without a silence (a sender that
//     restarted faster than the watchdog): "stale measurements" trip at once, new stream.
//   * Counter jump ahead by more than stream_restart_samples (one forged packet): refused and
//     counted, never stepped, not even fed to the watchdog (sample_stream.hpp).
//   * Repeats (sample <= the last one stepped, by at most stream_restart_samples): held and counted;
//     the controller holds its outputs and trips after max_bad_samples of them in a row.
//   * Board trip: a measurement whose board_status says TRIP_LATCHED while the controller is not
//     tripped -> mirrored as a "board" trip, so the controller's state says why the gates are off.
//   * Resets: refused while no stream is up (no measurements, or the watchdog fired): the reset
//     would only trip again, or worse, be applied later by surprise.
#pragma once

#include <atomic>
#include <cstdint>

#include "io_drivers/frontend.hpp"
#include "rt_app/app/sample_stream.hpp"
#include "rt_app/control/protection.hpp"

namespace svoc::app {

// A counter with one writer (the RT thread) that any thread may read.
class RtCounter {
 public:
  void Inc() noexcept { v_.store(v_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed); }
  std::uint64_t load() const noexcept { return v_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> v_{0};
};

struct StreamSupervisorConfig {
  bool lock_step = true;
  int meas_timeout_periods = 3;                       // wall clock: trip after this many silent periods
  std::int64_t period_ns = 50'000;                    // wall clock: the loop's period (for the trip's ms)
  std::int64_t lockstep_meas_timeout_ns = 2'000'000'000;  // lock-step: trip after this long without one
  std::uint64_t stream_restart_samples = 100;
};

struct StreamCounters {
  RtCounter sessions;       // streams started
  RtCounter meas_timeouts;  // watchdog trips
  RtCounter duplicates;     // repeated / reordered measurements held
  RtCounter stale;          // wall clock: periods without a fresh measurement
  RtCounter rejected;       // measurements too far ahead of the stream, never stepped
};

// A trip the control cycle must latch in the controller (cause kNone: none).
struct TripRequest {
  control::TripCause cause = control::TripCause::kNone;
  double value = 0.0, limit = 0.0;
  const char* what = nullptr;
  std::uint64_t sample = 0;  // the last sample stepped
  bool any() const noexcept { return cause != control::TripCause::kNone; }
  control::TripInfo Info() const noexcept {
    control::TripInfo t;
    t.cause = cause;
    t.value = value;
    t.limit = limit;
    t.what = what;
    t.sample = sample;
    return t;
  }
};

enum class MeasurementAction : std::uint8_t {
  kRefuse,  // not stepped, not answered, nothing changes (only counted)
  kRepeat,  // answered through the controller (which holds its outputs), not a new sample
  kStep,    // a new sample: resets, setpoints, one controller step, command; then OnStepped()
};

struct MeasurementDecision {
  MeasurementAction action = MeasurementAction::kRefuse;
  TripRequest trip;         // latch this first (jump back, board trip)
  bool new_stream = false;  // this measurement started a stream
};

// reset_t: what the control cycle does with an operator reset (reset_ack_t.error in brackets).
enum class ResetVerdict : std::uint8_t {
  kClear,            // clear the trip, re-arm the overrun policy (accepted)
  kNothingTripped,   // (1)
  kNoMeasurements,   // (2): no stream up
};

class StreamSupervisor {
 public:
  explicit StreamSupervisor(const StreamSupervisorConfig& cfg) noexcept : cfg_(cfg) {}

  // A measurement read at now_ns (its own receive stamp, when it has one, arms the watchdog).
  // controller_tripped: the controller's latched trip before this measurement.
  MeasurementDecision OnMeasurement(const io::Measurement& m, std::int64_t now_ns, bool controller_tripped) noexcept;
  // The cycle stepped `sample` (after a kStep decision).
  void OnStepped(std::uint64_t sample) noexcept {
    have_last_ = true;
    last_sample_ = static_cast<std::int64_t>(sample);
  }
  // Wall clock: a period without a fresh measurement. Lock-step: a wait for one timed out.
  TripRequest OnSilence(std::int64_t now_ns) noexcept;
  ResetVerdict JudgeReset(bool anything_tripped) const noexcept;

  bool streaming() const noexcept { return streaming_ && !link_lost_; }
  bool link_lost() const noexcept { return link_lost_; }
  bool has_last() const noexcept { return have_last_; }  // a sample stepped in this stream
  std::int64_t last_sample() const noexcept { return last_sample_; }  // -1: none ever
  const StreamCounters& counters() const noexcept { return counters_; }
  const StreamSupervisorConfig& config() const noexcept { return cfg_; }

 private:
  TripRequest Trip(control::TripCause cause, double value, double limit, const char* what = nullptr) const noexcept;
  TripRequest MeasurementTimeout(double elapsed_ms, double limit_ms) noexcept;

  StreamSupervisorConfig cfg_;
  StreamCounters counters_;
  bool streaming_ = false, link_lost_ = false, have_last_ = false;
  std::int64_t last_sample_ = -1;  // the last sample stepped (kept across streams: trip reports)
  int silent_periods_ = 0;
  std::int64_t last_meas_ns_ = 0;
};

}  // namespace svoc::app
