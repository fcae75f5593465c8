// The board's portable core in the per-sample mode (io_drivers/board/core/board_core.hpp) on a fake
// sample clock: the command watchdog, the overcurrent trip and its latch, the heartbeat timeout, the
// board heartbeat and the fault report's repeat, the re-arm edge, and that a reference passes
// through in the protocol's representation (the core only decides the clamp and the gates).
#include <gtest/gtest.h>

#include "io_drivers/board/core/board_core.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::board::core {
namespace {

struct Clock {  // the fake sample clock: one call = one sample
  BoardCore core;
  std::uint64_t n = 0;
  float i[3] = {0.0f, 0.0f, 0.0f};
  float vdc = 200.0f;
  std::uint16_t status = 0;
  const Output* Step(bool cmd, bool enable = true, bool hb = true, std::int16_t raw = 1000) {
    status = core.BeginSample(n, i, vdc);
    if (hb) core.OnControllerHeartbeat();
    if (cmd) {
      Command c;
      c.sample = static_cast<std::uint32_t>(n);
      c.ref_raw[0] = raw;
      c.ref_raw[1] = static_cast<std::int16_t>(-raw);
      c.gate_enable = enable;
      EXPECT_TRUE(core.OnCommand(c));
    }
    ++n;
    return &core.EndSample();
  }
};

TEST(BoardCore, TheWatchdogTripsOnTheNMissthSampleWithoutACommandAndHoldsTheReferenceBefore) {
  Clock c;
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(c.Step(true)->gates_enabled);
  const Output* o = c.Step(false);  // miss 1: the reference in force is held
  EXPECT_TRUE(o->gates_enabled);
  EXPECT_EQ(o->ref_raw[0], 1000);
  EXPECT_TRUE(c.Step(false)->gates_enabled);   // miss 2
  EXPECT_FALSE(c.Step(false)->gates_enabled);  // miss 3 = N_miss: off in that very sample
  EXPECT_TRUE(c.core.latched());
  FaultReport f;
  ASSERT_TRUE(c.core.TakeFaultReport(&f));
  EXPECT_EQ(f.code, Fault::kCmdTimeout);
  EXPECT_EQ(f.sample, 7u);
  EXPECT_EQ(c.core.counters().missed, 3u);
  // Commands again: still off until GATE_ENABLE 0 -> 1.
  EXPECT_FALSE(c.Step(true, true)->gates_enabled);
  EXPECT_FALSE(c.Step(true, false)->gates_enabled);
  EXPECT_TRUE(c.Step(true, true)->gates_enabled);
  EXPECT_FALSE(c.core.latched());
}

TEST(BoardCore, OvercurrentOnAnyPhaseTripsWithinTheSampleLatchesAndIsReportedEveryRepeatPeriod) {
  Clock c;
  c.Step(true);
  c.i[2] = 29.99f;  // below I_trip = 30 A: nothing
  EXPECT_TRUE(c.Step(true)->gates_enabled);
  c.i[2] = -30.01f;
  EXPECT_FALSE(c.Step(true)->gates_enabled);  // the sample that measured it
  EXPECT_TRUE(c.status & status::kTripOcC);
  EXPECT_TRUE(c.status & status::kTripLatched);
  FaultReport f;
  ASSERT_TRUE(c.core.TakeFaultReport(&f));
  EXPECT_EQ(f.code, Fault::kOvercurrent);
  EXPECT_EQ(f.sample, 2u);
  c.i[2] = 0.0f;
  int reports = 0;
  std::uint64_t first = 0;
  for (int k = 0; k < 4000; ++k) {
    EXPECT_FALSE(c.Step(true, true)->gates_enabled);  // latched: enable alone does not re-arm
    if (c.core.TakeFaultReport(&f) && reports++ == 0) first = c.n - 1;
  }
  EXPECT_EQ(reports, 2);  // due at the end of samples 2002 and 4002 (sent with the next measurement)
  EXPECT_EQ(first, 2u + c.core.config().fault_repeat_samples);
  EXPECT_EQ(c.core.counters().trips, 1u);
}

TEST(BoardCore, HeartbeatTimeoutTripsTheFirstSampleMoreThanTheLimitAfterTheLastHeartbeat) {
  Clock c;
  for (int k = 0; k < 10; ++k) c.Step(true);  // last heartbeat at sample 9
  std::uint64_t off = 0;
  while (c.n < 5000 && off == 0)
    if (!c.Step(true, true, /*hb=*/false)->gates_enabled) off = c.n - 1;
  EXPECT_EQ(off, 9u + c.core.config().hb_timeout_samples + 1u);
  EXPECT_TRUE(c.core.status() & status::kTripHbTimeout);
  FaultReport f;
  ASSERT_TRUE(c.core.TakeFaultReport(&f));
  EXPECT_EQ(f.code, Fault::kHbTimeout);
}

TEST(BoardCore, BoardHeartbeatEveryPeriodOfBoardTimeWithTheUptimeFromTheSampleCounter) {
  Clock c;
  int beats = 0;
  for (int k = 0; k <= 650; ++k) {
    c.status = c.core.BeginSample(c.n, c.i, c.vdc);
    Heartbeat h;
    if (c.core.HeartbeatDue(&h)) {
      EXPECT_EQ(c.n % 200, 0u);
      EXPECT_EQ(h.uptime_ms, static_cast<std::uint32_t>(c.n / 20));  // 50 us per sample
      ++beats;
    }
    c.core.OnControllerHeartbeat();
    ++c.n;
    c.core.EndSample();
  }
  EXPECT_EQ(beats, 4);  // 0, 200, 400, 600
}

TEST(BoardCore, AReferencePassesThroughInTheProtocolsRepresentationAndOnlyTheClampIsDecided) {
  Clock c;
  const Output* o = c.Step(true, true, true, 9999);  // 99.99 V < V_dc/2 = 100 V
  EXPECT_EQ(o->ref_raw[0], 9999);
  EXPECT_EQ(o->ref_raw[1], -9999);
  EXPECT_EQ(o->clamp[0], 0);
  EXPECT_NEAR(o->duty[0], 0.5 + 0.5 * 0.9999, 1e-6);
  EXPECT_FALSE(c.core.status() & status::kRefSaturated);
  o = c.Step(true, true, true, 10050);  // 100.5 V: clamped, the raw value is still the one sent
  EXPECT_EQ(o->ref_raw[0], 10050);
  EXPECT_EQ(o->clamp[0], 1);
  EXPECT_EQ(o->clamp[1], -1);
  EXPECT_EQ(o->clamp[2], 0);
  EXPECT_EQ(o->duty[0], 1.0f);
  EXPECT_EQ(o->duty[1], 0.0f);
  EXPECT_TRUE(c.core.status() & status::kRefSaturated);
  // Modulation mode: clamped only beyond the protocol's +-10000.
  c.core.BeginSample(c.n, c.i, c.vdc);
  c.core.OnControllerHeartbeat();
  Command m;
  m.sample = static_cast<std::uint32_t>(c.n++);
  m.mode = RefMode::kModulation;
  m.ref_raw[0] = 10000;
  m.ref_raw[1] = -10001;
  m.gate_enable = true;
  ASSERT_TRUE(c.core.OnCommand(m));
  o = &c.core.EndSample();
  EXPECT_EQ(o->clamp[0], 0);
  EXPECT_EQ(o->clamp[1], -1);
  EXPECT_EQ(o->duty[0], 1.0f);
}

TEST(BoardCore, ACommandForAnotherSampleIsLateAndUndervoltageKeepsTheGatesOffWithoutALatch) {
  Clock c;
  c.Step(true);
  c.core.BeginSample(c.n, c.i, c.vdc);
  Command late;
  late.sample = static_cast<std::uint32_t>(c.n - 1);
  late.gate_enable = true;
  EXPECT_FALSE(c.core.OnCommand(late));
  Command tag;  // classic: 8-bit tag, matched modulo 256
  tag.sample = static_cast<std::uint32_t>((c.n + 256) & 0xFF);
  tag.sample_bits = 8;
  tag.gate_enable = true;
  EXPECT_TRUE(c.core.OnCommand(tag));
  EXPECT_FALSE(c.core.OnCommand(tag));  // a second one for the same sample
  ++c.n;
  c.core.EndSample();
  EXPECT_EQ(c.core.counters().commands_late, 2u);
  EXPECT_TRUE(c.core.status() & status::kCmdRejected);
  c.vdc = 140.0f;  // below 150 V
  EXPECT_FALSE(c.Step(true)->gates_enabled);
  EXPECT_TRUE(c.status & status::kTripDcUv);
  EXPECT_FALSE(c.core.latched());
  c.vdc = 200.0f;
  EXPECT_TRUE(c.Step(true)->gates_enabled);
}

TEST(BoardCore, SamplesDoNotAllocate) {
  Clock c;
  svoc::test::MallocGuard guard;
  for (int k = 0; k < 5000; ++k) c.Step(k % 5 != 0);
  EXPECT_EQ(guard.Count(), 0u);
}

}  // namespace
}  // namespace svoc::board::core
