// svoc-rt's stream supervisor (rt_app/app/stream_supervisor.hpp) on a fake clock: the watchdog,
// sessions, restarts, repeats, the far-future check, board-trip mirroring and the reset rule, each
// asserted exactly (no threads, no wall time: these cannot flake under load).
#include <gtest/gtest.h>

#include <cstdint>

#include "io_drivers/board/board_protocol.hpp"
#include "rt_app/app/stream_supervisor.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::test {
namespace {

using app::MeasurementAction;
using app::ResetVerdict;
using app::StreamSupervisor;
using app::StreamSupervisorConfig;
using control::TripCause;

constexpr std::int64_t kMs = 1'000'000;

StreamSupervisorConfig WallClock(int periods = 3, std::int64_t period_ns = 50'000) {
  StreamSupervisorConfig c;
  c.lock_step = false;
  c.meas_timeout_periods = periods;
  c.period_ns = period_ns;
  c.stream_restart_samples = 100;
  return c;
}

StreamSupervisorConfig LockStep(std::int64_t timeout_ns) {
  StreamSupervisorConfig c;
  c.lock_step = true;
  c.lockstep_meas_timeout_ns = timeout_ns;
  c.stream_restart_samples = 100;
  return c;
}

io::Measurement Meas(std::uint64_t sample, std::uint32_t board_status = 0) {
  io::Measurement m;
  m.sample = sample;
  m.board_status = board_status;
  return m;
}

// Feeds samples [from, to) as the cycle would: every kStep is stepped.
void Stream(StreamSupervisor& s, std::uint64_t from, std::uint64_t to, std::int64_t now_ns = 0) {
  for (std::uint64_t k = from; k < to; ++k) {
    const app::MeasurementDecision d = s.OnMeasurement(Meas(k), now_ns, false);
    ASSERT_EQ(d.action, MeasurementAction::kStep) << "sample " << k;
    ASSERT_FALSE(d.trip.any()) << "sample " << k;
    s.OnStepped(k);
  }
}

TEST(StreamSupervisor, TheFirstMeasurementStartsAStreamAndIsStepped) {
  StreamSupervisor s(WallClock());
  EXPECT_FALSE(s.streaming());
  const app::MeasurementDecision d = s.OnMeasurement(Meas(7), 0, false);
  EXPECT_EQ(d.action, MeasurementAction::kStep);
  EXPECT_TRUE(d.new_stream);
  EXPECT_FALSE(d.trip.any());
  EXPECT_TRUE(s.streaming());
  EXPECT_EQ(s.counters().sessions.load(), 1u);
  s.OnStepped(7);
  EXPECT_EQ(s.last_sample(), 7);
  EXPECT_FALSE(s.OnMeasurement(Meas(8), 0, false).new_stream);
  EXPECT_EQ(s.counters().sessions.load(), 1u);
}

TEST(StreamSupervisor, WallClockSilenceTripsAfterExactlyTheConfiguredPeriodsAndNotOneBefore) {
  StreamSupervisor s(WallClock(3, 1'000'000));
  Stream(s, 0, 300);
  EXPECT_FALSE(s.OnSilence(0).any());
  EXPECT_FALSE(s.OnSilence(0).any());
  const app::TripRequest t = s.OnSilence(0);
  ASSERT_EQ(t.cause, TripCause::kMeasurementTimeout);
  EXPECT_DOUBLE_EQ(t.value, 3.0);  // ms: 3 periods of 1 ms
  EXPECT_DOUBLE_EQ(t.limit, 3.0);
  EXPECT_EQ(t.sample, 299u);  // the last sample it had
  EXPECT_EQ(s.counters().meas_timeouts.load(), 1u);
  EXPECT_EQ(s.counters().stale.load(), 3u);
  EXPECT_TRUE(s.link_lost());
  // Silence goes on: counted, but one stream is lost once.
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(s.OnSilence(0).any());
  EXPECT_EQ(s.counters().meas_timeouts.load(), 1u);
  EXPECT_EQ(s.counters().stale.load(), 13u);
}

TEST(StreamSupervisor, AFreshMeasurementStartsTheSilentPeriodCountAgain) {
  StreamSupervisor s(WallClock(3));
  Stream(s, 0, 10);
  for (std::uint64_t k = 10; k < 100; ++k) {  // 2 silent periods between measurements: never 3 in a row
    EXPECT_FALSE(s.OnSilence(0).any());
    EXPECT_FALSE(s.OnSilence(0).any());
    Stream(s, k, k + 1);
  }
  EXPECT_EQ(s.counters().meas_timeouts.load(), 0u);
  EXPECT_EQ(s.counters().stale.load(), 180u);
}

TEST(StreamSupervisor, TheWatchdogIsArmedOnlyByTheFirstMeasurement) {
  StreamSupervisor w(WallClock(3));
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(w.OnSilence(0).any());
  StreamSupervisor l(LockStep(50 * kMs));
  EXPECT_FALSE(l.OnSilence(3'600'000 * kMs).any());  // an hour before the plant came up
  EXPECT_EQ(w.counters().meas_timeouts.load() + l.counters().meas_timeouts.load(), 0u);
}

TEST(StreamSupervisor, LockStepSilenceTripsExactlyAtTheLimit) {
  StreamSupervisor s(LockStep(50 * kMs));
  const std::int64_t t0 = 1000 * kMs;
  Stream(s, 0, 8000, t0);
  EXPECT_FALSE(s.OnSilence(t0 + 50 * kMs - 1).any());
  const app::TripRequest t = s.OnSilence(t0 + 50 * kMs);
  ASSERT_EQ(t.cause, TripCause::kMeasurementTimeout);
  EXPECT_DOUBLE_EQ(t.value, 50.0);
  EXPECT_DOUBLE_EQ(t.limit, 50.0);
  EXPECT_EQ(t.sample, 7999u);
  EXPECT_FALSE(s.OnSilence(t0 + 500 * kMs).any());  // once per lost stream
  EXPECT_EQ(s.counters().meas_timeouts.load(), 1u);
  EXPECT_EQ(s.counters().stale.load(), 0u);  // lock-step stalls are the runner's count
}

TEST(StreamSupervisor, TheWatchdogMeasuresFromTheMeasurementsReceiveStampWhenItHasOne) {
  StreamSupervisor s(LockStep(50 * kMs));
  io::Measurement m = Meas(0);
  m.rx_time_ns = 100 * kMs;  // received at 100 ms, read at 130 ms
  s.OnMeasurement(m, 130 * kMs, false);
  s.OnStepped(0);
  EXPECT_FALSE(s.OnSilence(150 * kMs - 1).any());
  EXPECT_TRUE(s.OnSilence(150 * kMs).any());
}

TEST(StreamSupervisor, AMeasurementAfterTheWatchdogFiredStartsANewSessionAndAResetIsAllowedOnlyThen) {
  StreamSupervisor s(LockStep(50 * kMs));
  EXPECT_EQ(s.JudgeReset(true), ResetVerdict::kNoMeasurements);  // nothing received yet
  Stream(s, 0, 8000);
  ASSERT_TRUE(s.OnSilence(50 * kMs).any());
  EXPECT_EQ(s.JudgeReset(true), ResetVerdict::kNoMeasurements);  // the stream is lost
  // The restarted plant, its counter from 0: a new stream. The supervisor asks for no trip and
  // clears none: the measurement-timeout trip stays latched in the controller until a reset.
  const app::MeasurementDecision d = s.OnMeasurement(Meas(0), 300 * kMs, true);
  EXPECT_TRUE(d.new_stream);
  EXPECT_EQ(d.action, MeasurementAction::kStep);
  EXPECT_FALSE(d.trip.any());
  EXPECT_EQ(s.counters().sessions.load(), 2u);
  s.OnStepped(0);
  EXPECT_TRUE(s.streaming());
  EXPECT_EQ(s.JudgeReset(true), ResetVerdict::kClear);
  EXPECT_EQ(s.JudgeReset(false), ResetVerdict::kNothingTripped);
}

TEST(StreamSupervisor, ACounterJumpBackOfMoreThanTheRestartLimitTripsAtOnceAsStaleAndStartsASession) {
  StreamSupervisor s(LockStep(50 * kMs));
  Stream(s, 0, 6000);
  const app::MeasurementDecision d = s.OnMeasurement(Meas(2999), 0, false);
  ASSERT_EQ(d.trip.cause, TripCause::kStaleMeasurements);
  EXPECT_DOUBLE_EQ(d.trip.value, 3000.0);  // 5999 - 2999
  EXPECT_DOUBLE_EQ(d.trip.limit, 100.0);
  EXPECT_STREQ(d.trip.what, "sample counter jump back");
  EXPECT_EQ(d.trip.sample, 5999u);
  EXPECT_EQ(d.action, MeasurementAction::kStep);  // answered (with the gates off: the trip latches first)
  EXPECT_TRUE(d.new_stream);
  EXPECT_EQ(s.counters().sessions.load(), 2u);
  s.OnStepped(2999);
  Stream(s, 3000, 3010);  // the new stream goes on from there
}

TEST(StreamSupervisor, AJumpBackOf101TripsAndOf100IsARepeat) {
  StreamSupervisor a(LockStep(50 * kMs));
  Stream(a, 0, 1000);
  EXPECT_EQ(a.OnMeasurement(Meas(999 - 101), 0, false).trip.cause, TripCause::kStaleMeasurements);
  StreamSupervisor b(LockStep(50 * kMs));
  Stream(b, 0, 1000);
  const app::MeasurementDecision d = b.OnMeasurement(Meas(999 - 100), 0, false);
  EXPECT_FALSE(d.trip.any());
  EXPECT_EQ(d.action, MeasurementAction::kRepeat);
}

TEST(StreamSupervisor, RepeatedAndReorderedSamplesAreHeldAndCountedNeverStepped) {
  StreamSupervisor s(LockStep(50 * kMs));
  Stream(s, 0, 10);
  EXPECT_EQ(s.OnMeasurement(Meas(9), 0, false).action, MeasurementAction::kRepeat);  // retransmitted
  EXPECT_EQ(s.OnMeasurement(Meas(9), 0, false).action, MeasurementAction::kRepeat);
  EXPECT_EQ(s.OnMeasurement(Meas(5), 0, false).action, MeasurementAction::kRepeat);  // reordered
  EXPECT_EQ(s.counters().duplicates.load(), 3u);
  EXPECT_EQ(s.last_sample(), 9);
  EXPECT_EQ(s.counters().sessions.load(), 1u);
  Stream(s, 10, 12);
}

TEST(StreamSupervisor, ARepeatKeepsTheWatchdogFed) {
  StreamSupervisor s(LockStep(50 * kMs));
  Stream(s, 0, 10, 0);
  s.OnMeasurement(Meas(9), 40 * kMs, false);  // a retransmission is a sign of life
  EXPECT_FALSE(s.OnSilence(89 * kMs).any());
  EXPECT_TRUE(s.OnSilence(90 * kMs).any());
}

TEST(StreamSupervisor, AFarFutureSampleIsRefusedCountedAndDoesNotFeedTheWatchdog) {
  StreamSupervisor s(LockStep(50 * kMs));
  Stream(s, 0, 100, 0);
  const app::MeasurementDecision d = s.OnMeasurement(Meas(std::uint64_t{1} << 62), 40 * kMs, false);
  EXPECT_EQ(d.action, MeasurementAction::kRefuse);
  EXPECT_FALSE(d.trip.any());
  EXPECT_EQ(s.OnMeasurement(Meas(99 + 101), 40 * kMs, false).action, MeasurementAction::kRefuse);
  EXPECT_EQ(s.counters().rejected.load(), 2u);
  EXPECT_EQ(s.last_sample(), 99);
  EXPECT_TRUE(s.OnSilence(50 * kMs).any()) << "a forged packet kept the watchdog from firing";
  // 100 ahead is still the stream (a burst of lost packets).
  StreamSupervisor t(LockStep(50 * kMs));
  Stream(t, 0, 100);
  EXPECT_EQ(t.OnMeasurement(Meas(99 + 100), 0, false).action, MeasurementAction::kStep);
}

TEST(StreamSupervisor, ABoardTripIsMirroredOnlyWhileTheControllerIsNotTripped) {
  StreamSupervisor s(LockStep(50 * kMs));
  Stream(s, 0, 10);
  const std::uint32_t st = board::status::kTripLatched | board::status::kTripOcA;
  const app::MeasurementDecision d = s.OnMeasurement(Meas(10, st), 0, false);
  ASSERT_EQ(d.trip.cause, TripCause::kBoardTrip);
  EXPECT_DOUBLE_EQ(d.trip.value, static_cast<double>(st));
  EXPECT_EQ(d.trip.sample, 9u);
  EXPECT_EQ(d.action, MeasurementAction::kStep);
  s.OnStepped(10);
  EXPECT_FALSE(s.OnMeasurement(Meas(11, st), 0, true).trip.any());  // already tripped: the first cause stays
  s.OnStepped(11);
  // Without TRIP_LATCHED (a missed command, say) nothing is mirrored.
  EXPECT_FALSE(s.OnMeasurement(Meas(12, board::status::kCmdMissed), 0, false).trip.any());
  s.OnStepped(12);
  // On a repeated sample too.
  const app::MeasurementDecision r = s.OnMeasurement(Meas(11, st), 0, false);
  EXPECT_EQ(r.action, MeasurementAction::kRepeat);
  EXPECT_EQ(r.trip.cause, TripCause::kBoardTrip);
}

TEST(StreamSupervisor, AJumpBackOnABoardTripReportsTheJumpBack) {
  StreamSupervisor s(LockStep(50 * kMs));
  Stream(s, 0, 1000);
  const app::MeasurementDecision d = s.OnMeasurement(Meas(0, board::status::kTripLatched), 0, false);
  EXPECT_EQ(d.trip.cause, TripCause::kStaleMeasurements);
}

// The RT thread calls the supervisor every cycle: every path is allocation-free.
TEST(StreamSupervisor, NoPathCallsTheHeap) {
  StreamSupervisor w(WallClock(3));
  StreamSupervisor l(LockStep(50 * kMs));
  std::size_t calls = 0;
  {
    MallocGuard guard;
    for (StreamSupervisor* s : {&w, &l}) {
      (void)s->JudgeReset(true);
      for (std::uint64_t k = 0; k < 1000; ++k) {
        (void)s->OnMeasurement(Meas(k), 0, false);
        s->OnStepped(k);
      }
      (void)s->OnMeasurement(Meas(999), 0, false);                          // repeat
      (void)s->OnMeasurement(Meas(1000, board::status::kTripLatched), 0, false);  // board trip
      (void)s->OnMeasurement(Meas(std::uint64_t{1} << 62), 0, false);       // far future
      (void)s->OnMeasurement(Meas(10), 0, false);                           // jump back
      for (int i = 0; i < 5; ++i) (void)s->OnSilence(100 * kMs);            // watchdog
      (void)s->JudgeReset(true);
    }
    calls = guard.Count();
  }
  EXPECT_EQ(calls, 0u);
  EXPECT_EQ(w.counters().meas_timeouts.load() + l.counters().meas_timeouts.load(), 2u);
}

}  // namespace
}  // namespace svoc::test
