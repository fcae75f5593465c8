// The board's reaction to missing, late, repeated commands, heartbeat loss and overcurrent
// (docs/BOARD_PROTOCOL.md section 5), on simulated board time.
#include <gtest/gtest.h>

#include <random>

#include "io_drivers/board/board_logic.hpp"
#include "io_drivers/board/can_codec.hpp"

namespace svoc::board {
namespace {

struct Harness {
  BoardLogic logic;
  std::uint64_t n = 0;
  std::array<double, 3> i{};
  double vdc = 200.0;
  std::uint16_t last_status = 0;
  // One sample; `cmd`: send a valid command, `hb`: a controller heartbeat.
  BoardOutput Step(bool cmd, bool enable = true, bool hb = true, double ref = 10.0) {
    last_status = logic.BeginSample(n, i, vdc);
    if (hb) logic.OnControllerHeartbeat();
    if (cmd) {
      CommandPayload c;
      c.sample = static_cast<std::uint32_t>(n);
      c.sample_bits = 32;
      c.ref = {ref, -ref, 0.0};
      c.gate_enable = enable;
      logic.OnCommand(c);
    }
    ++n;
    return logic.EndSample();
  }
};

TEST(BoardLogic, AppliesValidCommandsAndHoldsOverASingleMiss) {
  Harness h;
  BoardOutput o = h.Step(true);
  EXPECT_TRUE(o.gates_enabled);
  EXPECT_DOUBLE_EQ(o.u_leg_v[0], 10.0);
  o = h.Step(false);  // one miss: hold
  EXPECT_TRUE(o.gates_enabled);
  EXPECT_DOUBLE_EQ(o.u_leg_v[1], -10.0);
  h.Step(true);
  EXPECT_TRUE(h.last_status & status::kCmdMissed);  // reported in the next measurement
  EXPECT_EQ(h.logic.stats().missed, 1u);
  EXPECT_FALSE(h.logic.latched());
}

TEST(BoardLogic, GatesOffAfterNMissConsecutiveMissingCommands) {
  Harness h;
  h.Step(true);
  EXPECT_TRUE(h.Step(false).gates_enabled);
  EXPECT_TRUE(h.Step(false).gates_enabled);
  EXPECT_FALSE(h.Step(false).gates_enabled);  // the 3rd consecutive miss
  EXPECT_TRUE(h.logic.latched());
  FaultPayload f;
  ASSERT_TRUE(h.logic.TakeFaultReport(&f));
  EXPECT_EQ(f.code, FaultCode::kCmdTimeout);
  EXPECT_FALSE(h.logic.TakeFaultReport(&f));
  // Commands again: still off (latched) until GATE_ENABLE 0 -> 1.
  EXPECT_FALSE(h.Step(true, true).gates_enabled);
  EXPECT_EQ(h.logic.state(), NodeState::kFault);
  EXPECT_FALSE(h.Step(true, false).gates_enabled);
  EXPECT_TRUE(h.Step(true, true).gates_enabled);
  EXPECT_FALSE(h.logic.latched());
}

TEST(BoardLogic, LateRepeatedAndSecondCommandsDoNotCount) {
  Harness h;
  h.Step(true);
  // A command for the previous sample (late) is not this sample's command.
  h.logic.BeginSample(h.n, h.i, h.vdc);
  h.logic.OnControllerHeartbeat();
  CommandPayload late;
  late.sample = static_cast<std::uint32_t>(h.n - 1);
  late.gate_enable = true;
  h.logic.OnCommand(late);
  ++h.n;
  h.logic.EndSample();
  EXPECT_EQ(h.logic.stats().commands_late, 1u);
  EXPECT_EQ(h.logic.stats().missed, 1u);
  // Classic 8-bit tags match modulo 256.
  h.logic.BeginSample(h.n, h.i, h.vdc);
  CommandPayload tag;
  tag.sample = static_cast<std::uint32_t>(h.n & 0xFF);
  tag.sample_bits = 8;
  tag.gate_enable = true;
  h.logic.OnCommand(tag);
  h.logic.OnCommand(tag);  // a second one for the same sample: rejected
  ++h.n;
  EXPECT_TRUE(h.logic.EndSample().gates_enabled);
  EXPECT_EQ(h.logic.stats().commands_late, 2u);
  h.logic.OnRejectedFrame();  // e.g. a repeated rolling counter, reported by the decoder
  EXPECT_EQ(h.logic.rx_errors(), 1);
}

TEST(BoardLogic, HeartbeatTimeoutDisablesTheGatesAfter50ms) {
  Harness h;
  const int per_50ms = static_cast<int>(kHeartbeatTimeoutS / 50e-6);  // 1000 samples
  for (int k = 0; k < 10; ++k) h.Step(true);
  int off_at = -1;
  for (int k = 0; k < 2 * per_50ms; ++k) {
    if (!h.Step(true, true, /*hb=*/false).gates_enabled) {
      off_at = k;
      break;
    }
  }
  // Last heartbeat at sample 9; the trip at the first sample n with (n - 9) Ts > 50 ms, n = 10 + k.
  EXPECT_GE(off_at, per_50ms - 1);
  EXPECT_LE(off_at, per_50ms);
  FaultPayload f;
  ASSERT_TRUE(h.logic.TakeFaultReport(&f));
  EXPECT_EQ(f.code, FaultCode::kHbTimeout);
  EXPECT_TRUE(h.logic.status() & status::kTripHbTimeout);
}

TEST(BoardLogic, OvercurrentTripsWithinTheSampleAndTheReportRepeats) {
  Harness h;
  h.Step(true);
  h.i = {0.0, -31.0, 0.0};
  EXPECT_FALSE(h.Step(true).gates_enabled);
  EXPECT_TRUE(h.last_status & status::kTripOcB);
  FaultPayload f;
  ASSERT_TRUE(h.logic.TakeFaultReport(&f));
  EXPECT_EQ(f.code, FaultCode::kOvercurrent);
  h.i = {};
  for (int k = 0; k < 2100; ++k) h.Step(true, true);  // latched; 100 ms later the report repeats
  EXPECT_TRUE(h.logic.TakeFaultReport(&f));
  EXPECT_TRUE(h.logic.latched());
}

TEST(BoardLogic, ModulationIndexAndClampToHalfTheDcLink) {
  Harness h;
  h.logic.BeginSample(h.n, h.i, h.vdc);
  h.logic.OnControllerHeartbeat();
  CommandPayload c;
  c.sample = 0;
  c.mode = RefMode::kModulation;
  c.ref = {0.5, -1.0, 0.0};
  c.gate_enable = true;
  h.logic.OnCommand(c);
  ++h.n;
  BoardOutput o = h.logic.EndSample();
  EXPECT_DOUBLE_EQ(o.u_leg_v[0], 50.0);
  EXPECT_DOUBLE_EQ(o.u_leg_v[1], -100.0);
  o = h.Step(true, true, true, 150.0);
  EXPECT_DOUBLE_EQ(o.u_leg_v[0], 100.0);
  EXPECT_DOUBLE_EQ(o.u_leg_v[1], -100.0);
  EXPECT_TRUE(h.logic.status() & status::kRefSaturated);
}

// The board emulator gives the plant the decoded reference bit for bit (the core decides, the value
// passes through): voltage and modulation commands through the FD codec, 2000 random ones, none
// beyond V_dc/2, each leg voltage == the decoded value (times V_dc/2 in modulation mode), exactly.
TEST(BoardLogic, TheLegVoltageIsTheDecodedReferenceBitForBit) {
  Harness h;
  CanEncoder enc;
  CanDecoder dec;
  std::mt19937 g(11);
  std::uniform_real_distribution<double> v(-99.0, 99.0), m(-1.0, 1.0), vdc(198.0, 202.0);
  for (int k = 0; k < 2000; ++k) {
    const bool mod = k % 2 == 1;
    h.vdc = vdc(g);
    h.logic.BeginSample(h.n, h.i, h.vdc);
    h.logic.OnControllerHeartbeat();
    CommandPayload c;
    c.sample = static_cast<std::uint32_t>(h.n);
    c.mode = mod ? RefMode::kModulation : RefMode::kVoltage;
    for (double& r : c.ref) r = mod ? m(g) : v(g);
    c.gate_enable = true;
    CanFrame f;
    enc.EncodeCommand(c, Variant::kFd, &f);
    Decoded d;
    ASSERT_EQ(dec.Decode(f, &d), DecodeResult::kOk);
    h.logic.OnCommand(d.cmd);
    ++h.n;
    const BoardOutput o = h.logic.EndSample();
    ASSERT_TRUE(o.gates_enabled);
    for (std::size_t x = 0; x < 3; ++x) {
      const double expect = mod ? d.cmd.ref[x] * (h.vdc / 2.0) : d.cmd.ref[x];
      ASSERT_EQ(o.u_leg_v[x], expect) << k << " " << x;
    }
  }
  EXPECT_EQ(h.logic.stats().saturated, 0u);
}

}  // namespace
}  // namespace svoc::board
