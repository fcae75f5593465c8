// The two sides of the board link's session (io_drivers/board/host_session.hpp, board_session.hpp)
// on a fake clock: the controller's session on a hand-advanced now_ns, the board's on its sample
// counter (board time = sample x T_x). Deterministic: no sockets, no threads, no wall time.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "io_drivers/board/board_session.hpp"
#include "io_drivers/board/host_session.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::board {
namespace {

constexpr std::int64_t kMs = 1000000;

Decoded Meas(std::uint32_t raw_sample, std::uint8_t bits, double i_a = 0.0, std::uint16_t status = 0) {
  Decoded d;
  d.kind = MsgKind::kMeasurement;
  d.meas.sample = raw_sample;
  d.meas.sample_bits = bits;
  d.meas.i_inv_a = {i_a, -i_a, 0.0};
  d.meas.v_dc_v = 200.0;
  d.meas.status = status;
  return d;
}

io::Command Cmd(std::uint64_t sample, bool gates = true) {
  io::Command c;
  c.sample = sample;
  c.v_inv_ref_v = {10.0, -5.0, -5.0};
  c.modulation = {0.1, -0.05, -0.05};
  c.gates_enabled = gates;
  return c;
}

HostSessionConfig SerialLike() {
  HostSessionConfig c;
  c.sample_period_s = 50e-6;
  return c;
}

TEST(HostSession, TheSixteenBitSampleCounterIsWidenedAcrossItsWrap) {
  HostSession s(SerialLike());
  s.Start(0);
  io::Measurement m;
  const std::uint32_t raw[] = {65534, 65535, 0, 1};
  const std::uint64_t want[] = {65534, 65535, 65536, 65537};
  for (int k = 0; k < 4; ++k) {
    s.OnFrame(Meas(raw[k], 16), 1000 + k);
    ASSERT_TRUE(s.TakeMeasurement(&m));
    EXPECT_EQ(m.sample, want[k]);
    EXPECT_EQ(m.rx_time_ns, 1000 + k);
  }
  EXPECT_DOUBLE_EQ(m.t_s, 65537 * 50e-6);
  EXPECT_EQ(s.stats().counter_gaps, 0u);
  EXPECT_EQ(s.stats().rx, 4u);
  EXPECT_FALSE(s.TakeMeasurement(&m));  // read once
}

TEST(HostSession, SampleTimeFollowsTheConfiguredExchangeRate) {
  HostSessionConfig c;
  c.exchange_rate_hz = 20000.0;
  HostSession s(c);
  s.OnFrame(Meas(30000, 32), 0);
  io::Measurement m;
  ASSERT_TRUE(s.TakeMeasurement(&m));
  EXPECT_DOUBLE_EQ(m.t_s, 1.5);
}

TEST(HostSession, AGapIsCountedAndAnUnreadMeasurementIsOverwrittenAndCounted) {
  HostSession s(SerialLike());
  io::Measurement m;
  s.OnFrame(Meas(0, 32), 0);
  ASSERT_TRUE(s.TakeMeasurement(&m));
  s.OnFrame(Meas(1, 32, 1.0), 0);
  s.OnFrame(Meas(3, 32, 3.0, status::kTripLatched), 0);  // sample 2 lost; sample 1 never read
  EXPECT_EQ(s.stats().counter_gaps, 1u);
  EXPECT_EQ(s.stats().rx_dropped, 1u);
  ASSERT_TRUE(s.TakeMeasurement(&m));
  EXPECT_EQ(m.sample, 3u);  // the newest
  EXPECT_DOUBLE_EQ(m.i_inv_a[0], 3.0);
  EXPECT_EQ(m.board_status, status::kTripLatched);  // mirrored as sent, for the controller to act on
  s.OnFrame(Meas(3, 32), 0);  // repeated sample: a gap (not +1), passed on
  EXPECT_EQ(s.stats().counter_gaps, 2u);
  EXPECT_TRUE(s.has_measurement());
}

TEST(HostSession, BoardHeartbeatsAndFaultReportsAreKeptAndRejectionsCounted) {
  HostSession s(SerialLike());
  Decoded hb;
  hb.kind = MsgKind::kBoardHeartbeat;
  hb.hb.state = NodeState::kFault;
  hb.hb.uptime_ms = 1234;
  Decoded f;
  f.kind = MsgKind::kFault;
  f.fault = FaultPayload{FaultCode::kCmdTimeout, status::kTripCmdTimeout, 1002};
  Decoded cmd;  // for the board, not for us
  cmd.kind = MsgKind::kCommand;
  s.OnFrame(hb, 0);
  s.OnFrame(f, 0);
  s.OnFrame(cmd, 0);
  s.OnRejected();
  EXPECT_EQ(s.rx().heartbeats_rx, 1u);
  EXPECT_EQ(s.rx().last_board_heartbeat.uptime_ms, 1234u);
  EXPECT_EQ(s.rx().faults_rx, 1u);
  EXPECT_EQ(s.rx().last_fault.code, FaultCode::kCmdTimeout);
  EXPECT_EQ(s.rx().last_fault.sample, 1002u);
  EXPECT_FALSE(s.has_measurement());
  EXPECT_EQ(s.stats().decode_errors, 1u);
}

// Wall clock: one command per ms with the sample counter far from the 200-sample rule: a heartbeat
// at the first command and then every 10 ms of now_ns, uptime measured from Start.
TEST(HostSession, ControllerHeartbeatEveryTenMillisecondsOfWallClock) {
  HostSessionConfig c;
  c.exchange_rate_hz = 20000.0;  // heartbeat period = 200 samples
  HostSession s(c);
  const std::int64_t t0 = 5000 * kMs;
  s.Start(t0);
  std::vector<int> at;
  for (int k = 0; k < 35; ++k) {
    const HostTx tx = s.OnCommand(Cmd(static_cast<std::uint64_t>(k)), t0 + k * kMs, 0);
    if (tx.heartbeat) {
      at.push_back(k);
      EXPECT_EQ(tx.hb.uptime_ms, static_cast<std::uint32_t>(k));
    }
  }
  EXPECT_EQ(at, (std::vector<int>{0, 10, 20, 30}));
}

// Lock-step faster than real time: the clock stands still, the heartbeat still goes out every
// heartbeat period of sample time (10 ms x 20 kHz = 200 samples).
TEST(HostSession, ControllerHeartbeatEveryTwoHundredSamplesWhenTheClockStandsStill) {
  HostSessionConfig c;
  c.exchange_rate_hz = 20000.0;
  HostSession s(c);
  s.Start(0);
  std::vector<int> at;
  for (int k = 0; k <= 600; ++k) {
    if (s.OnCommand(Cmd(static_cast<std::uint64_t>(k)), 1 * kMs, 0).heartbeat) at.push_back(k);
  }
  EXPECT_EQ(at, (std::vector<int>{0, 200, 400, 600}));
}

TEST(HostSession, CommandCarriesTheConfiguredReferenceGateStateAndSaturatedRxErrors) {
  HostSessionConfig c;
  c.mode = RefMode::kModulation;
  HostSession s(c);
  s.Start(0);
  HostTx tx = s.OnCommand(Cmd(70000, true), 0, 300);
  ASSERT_TRUE(tx.heartbeat);
  EXPECT_EQ(tx.hb.state, NodeState::kRunning);
  EXPECT_EQ(tx.hb.rx_errors, 255);  // saturating uint8
  EXPECT_EQ(tx.cmd.sample, 70000u);
  EXPECT_EQ(tx.cmd.mode, RefMode::kModulation);
  EXPECT_DOUBLE_EQ(tx.cmd.ref[0], 0.1);  // the modulation index, not the voltage
  EXPECT_TRUE(tx.cmd.gate_enable);
  tx = s.OnCommand(Cmd(70001, false), 20 * kMs, 7);
  ASSERT_TRUE(tx.heartbeat);
  EXPECT_EQ(tx.hb.state, NodeState::kStandby);
  EXPECT_EQ(tx.hb.rx_errors, 7);
  EXPECT_FALSE(tx.cmd.gate_enable);
  HostSession v(SerialLike());
  EXPECT_DOUBLE_EQ(v.OnCommand(Cmd(1), 0, 0).cmd.ref[0], 10.0);  // voltage mode: the volts
}

TEST(HostSession, SendOutcomesAreCountedAsTxOrTxDropped) {
  HostSession s(SerialLike());
  s.OnCommandSent(true);
  s.OnCommandSent(false);
  s.OnHeartbeatSent(true);
  s.OnHeartbeatSent(false);
  s.CountRxDropped(4);
  EXPECT_EQ(s.stats().tx, 1u);
  EXPECT_EQ(s.stats().tx_dropped, 2u);
  EXPECT_EQ(s.stats().rx_dropped, 4u);
}

TEST(HostSession, FramesAndCommandsDoNotAllocate) {
  HostSession s(SerialLike());
  s.Start(0);
  io::Measurement m;
  svoc::test::MallocGuard guard;
  for (std::uint32_t k = 0; k < 1000; ++k) {
    s.OnFrame(Meas(k, 16), k);
    s.TakeMeasurement(&m);
    s.OnCommandSent(true);
    (void)s.OnCommand(Cmd(k), static_cast<std::int64_t>(k) * 50000, 0);
  }
  EXPECT_EQ(guard.Count(), 0u);
}

// The board side, one sample at a time; `cmd`: a valid command for the sample arrives.
struct Board {
  BoardSession s;
  SampleValues v{{0.0, 0.0, 0.0}, {}, {}, 200.0};
  explicit Board(const BoardSessionConfig& c = {}) : s(c) {}
  BoardTx Step(bool cmd, bool hb = true, bool plant_ok = true, int rejected = 0) {
    if (hb) {
      Decoded d;
      d.kind = MsgKind::kCtrlHeartbeat;
      s.OnFrame(d);
    }
    const BoardTx tx = s.BeginSample(v);
    for (int k = 0; k < rejected; ++k) s.OnRejected();  // while the board waits for the command
    if (cmd) {
      Decoded d;
      d.kind = MsgKind::kCommand;
      d.cmd.sample = static_cast<std::uint32_t>(s.sample());
      d.cmd.ref = {20.0, -10.0, -10.0};
      d.cmd.gate_enable = true;
      s.OnFrame(d);
    }
    s.EndSample();
    s.OnPlantStep(plant_ok);
    return tx;
  }
};

TEST(BoardSession, MeasurementCarriesTheSampleTheValuesAndTheLogicsStatus) {
  Board b;
  b.v.i_inv_a = {1.5, -0.5, -1.0};
  b.v.v_dc_v = 120.0;  // below the 150 V undervoltage limit
  const BoardTx tx = b.Step(true);
  EXPECT_EQ(tx.meas.sample, 0u);
  EXPECT_DOUBLE_EQ(tx.meas.i_inv_a[0], 1.5);
  EXPECT_DOUBLE_EQ(tx.meas.v_dc_v, 120.0);
  EXPECT_TRUE(tx.meas.status & status::kTripDcUv);
  EXPECT_FALSE(b.s.last_output().gates_enabled);  // never enabled under undervoltage
  b.v.v_dc_v = 200.0;
  EXPECT_EQ(b.Step(true).meas.sample, 1u);
  EXPECT_TRUE(b.s.last_output().gates_enabled);
  EXPECT_DOUBLE_EQ(b.s.last_output().u_leg_v[0], 20.0);
  EXPECT_EQ(b.s.logic().stats().commands_ok, 2u);
  EXPECT_EQ(b.s.stats().heartbeats_rx, 2u);
}

// 10 ms of board time at T_x = 50 us: samples 0, 200, 400; uptime is board time.
TEST(BoardSession, BoardHeartbeatEveryTenMillisecondsOfBoardTime) {
  Board b;
  std::vector<int> at;
  for (int k = 0; k <= 450; ++k) {
    const BoardTx tx = b.Step(true);
    if (tx.heartbeat) {
      at.push_back(k);
      EXPECT_EQ(tx.hb.uptime_ms, static_cast<std::uint32_t>(k / 20));
      EXPECT_EQ(tx.hb.state, k == 0 ? NodeState::kStandby : NodeState::kRunning);
    }
  }
  EXPECT_EQ(at, (std::vector<int>{0, 200, 400}));
  EXPECT_EQ(b.s.stats().heartbeats_tx, 3u);
}

// No command for N_miss = 3 samples: the trip in sample 2, its report with the next measurement
// (sample 3), then every 100 ms (2000 samples) while latched.
TEST(BoardSession, FaultReportWithTheMeasurementAfterTheTripThenEveryHundredMilliseconds) {
  Board b;
  std::vector<int> at;
  for (int k = 0; k < 4500; ++k) {
    const BoardTx tx = b.Step(false);
    if (tx.fault) {
      at.push_back(k);
      EXPECT_EQ(tx.fault_report.code, FaultCode::kCmdTimeout);
      EXPECT_EQ(tx.fault_report.sample, 2u);
    }
  }
  EXPECT_EQ(at, (std::vector<int>{3, 2003, 4003}));
  EXPECT_EQ(b.s.stats().faults_tx, 3u);
  EXPECT_TRUE(b.s.logic().latched());
}

TEST(BoardSession, RejectedFramesAreCountedAndReportedInTheNextStatus) {
  Board b;
  b.Step(true);
  const BoardTx during = b.Step(true, true, true, 2);  // two frames rejected during sample 1
  EXPECT_EQ(b.s.logic().stats().frames_rejected, 2u);
  EXPECT_FALSE(during.meas.status & status::kCmdRejected);  // sent before them
  EXPECT_TRUE(b.Step(true).meas.status & status::kCmdRejected);
  EXPECT_FALSE(b.Step(true).meas.status & status::kCmdRejected);  // one sample without: cleared
  EXPECT_EQ(b.s.logic().rx_errors(), 2);
  EXPECT_EQ(b.s.logic().stats().commands_ok, 4u);  // a rejected frame does not cost the valid command
}

// The plant's failed steps are counted whatever carries the link (the serial emulator used not to).
TEST(BoardSession, PlantErrorsAreCountedAndTheSampleAdvances) {
  Board b;
  b.Step(true, true, true);
  b.Step(true, true, false);
  b.Step(true, true, false);
  EXPECT_EQ(b.s.stats().plant_errors, 2u);
  EXPECT_EQ(b.s.stats().samples, 3u);
  EXPECT_EQ(b.s.sample(), 3u);
}

TEST(BoardSession, SamplesDoNotAllocate) {
  Board b;
  svoc::test::MallocGuard guard;
  for (int k = 0; k < 3000; ++k) b.Step(k % 7 != 0);
  EXPECT_EQ(guard.Count(), 0u);
}

}  // namespace
}  // namespace svoc::board
