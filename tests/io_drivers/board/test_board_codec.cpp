// CAN codec of the board protocol: every frame round-trips, scaling and saturation at the range
// limits, wrong DLC / unknown id / bad counter rejected and counted.
#include <gtest/gtest.h>

#include <array>

#include "io_drivers/board/can_codec.hpp"

namespace svoc::board {
namespace {

MeasPayload SampleMeas(std::uint32_t sample) {
  MeasPayload m;
  m.sample = sample;
  m.i_inv_a = {12.346, -7.5, 0.002};
  m.v_pcc_v = {70.71, -35.36, -35.35};
  m.v_grid_v = {-1.23, 300.0, -300.0};
  m.v_dc_v = 200.05;
  m.status = status::kGatesEnabled | status::kTripOcB | status::kTripLatched;
  return m;
}

void ExpectMeasNear(const MeasPayload& a, const MeasPayload& b) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.i_inv_a[k], b.i_inv_a[k], scale::kCurrentA / 2 + 1e-12);
    EXPECT_NEAR(a.v_pcc_v[k], b.v_pcc_v[k], scale::kVoltageV / 2 + 1e-12);
    EXPECT_NEAR(a.v_grid_v[k], b.v_grid_v[k], scale::kVoltageV / 2 + 1e-12);
  }
  EXPECT_NEAR(a.v_dc_v, b.v_dc_v, scale::kVdcV / 2 + 1e-12);
  EXPECT_EQ(a.status, b.status);
}

TEST(BoardCodec, ClassicMeasurementRoundTrips) {
  CanEncoder enc;
  CanDecoder dec;
  for (std::uint32_t s : {0u, 1u, 255u, 256u, 0xFFFFFFu, 0x1234567u}) {
    std::array<CanFrame, 4> f{};
    ASSERT_EQ(enc.EncodeMeasurement(SampleMeas(s), Variant::kClassic, f.data()), 4);
    Decoded d;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(f[k].len, 8);
      EXPECT_FALSE(f[k].fd);
      EXPECT_EQ(dec.Decode(f[k], &d), DecodeResult::kPartial);
    }
    ASSERT_EQ(dec.Decode(f[3], &d), DecodeResult::kOk);
    ASSERT_EQ(d.kind, MsgKind::kMeasurement);
    EXPECT_EQ(d.meas.sample, s & 0xFFFFFF);
    EXPECT_EQ(d.meas.sample_bits, 24);
    ExpectMeasNear(d.meas, SampleMeas(s));
  }
  EXPECT_EQ(dec.stats().rejected(), 0u);
  EXPECT_EQ(dec.stats().lost_frames, 0u);
  EXPECT_EQ(enc.stats().saturated, 0u);
}

TEST(BoardCodec, FdMeasurementRoundTrips) {
  CanEncoder enc;
  CanDecoder dec;
  for (std::uint32_t s : {0u, 7u, 0xFFFFFFFFu}) {
    CanFrame f[4];
    ASSERT_EQ(enc.EncodeMeasurement(SampleMeas(s), Variant::kFd, f), 1);
    EXPECT_EQ(f[0].id, id::kMeasFd);
    EXPECT_EQ(f[0].len, 32);
    EXPECT_TRUE(f[0].fd);
    EXPECT_TRUE(f[0].brs);
    Decoded d;
    ASSERT_EQ(dec.Decode(f[0], &d), DecodeResult::kOk);
    EXPECT_EQ(d.meas.sample, s);
    ExpectMeasNear(d.meas, SampleMeas(s));
  }
}

TEST(BoardCodec, CommandsRoundTripBothModesBothVariants) {
  for (Variant v : {Variant::kClassic, Variant::kFd}) {
    for (RefMode mode : {RefMode::kVoltage, RefMode::kModulation}) {
      CanEncoder enc;
      CanDecoder dec;
      CommandPayload c;
      c.sample = 0xABCDEF12;
      c.mode = mode;
      c.ref = mode == RefMode::kVoltage ? std::array<double, 3>{99.99, -12.34, 0.0}
                                        : std::array<double, 3>{0.9999, -0.5, 0.0001};
      c.gate_enable = true;
      CanFrame f;
      enc.EncodeCommand(c, v, &f);
      EXPECT_EQ(f.len, v == Variant::kFd ? 12 : 8);
      Decoded d;
      ASSERT_EQ(dec.Decode(f, &d), DecodeResult::kOk);
      ASSERT_EQ(d.kind, MsgKind::kCommand);
      EXPECT_EQ(d.cmd.mode, mode);
      EXPECT_TRUE(d.cmd.gate_enable);
      EXPECT_EQ(d.cmd.sample, v == Variant::kFd ? 0xABCDEF12u : 0x12u);
      const double q = mode == RefMode::kVoltage ? scale::kVoltageV : scale::kModulation;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(d.cmd.ref[k], c.ref[k], q / 2 + 1e-12);
      c.gate_enable = false;
      enc.EncodeCommand(c, v, &f);
      ASSERT_EQ(dec.Decode(f, &d), DecodeResult::kOk);
      EXPECT_FALSE(d.cmd.gate_enable);
    }
  }
}

// Protocol v2 (docs/BOARD_PROTOCOL.md section 9.4): the heartbeat carries PROTO_VERSION 2 and the link
// mode in v1's reserved nibble; a v1 heartbeat's bytes are what they were (reserved nibble 0).
TEST(BoardCodec, AV2HeartbeatCarriesTheVersionAndLinkModeAndAV1HeartbeatKeepsItsBytes) {
  CanEncoder enc;
  CanDecoder dec;
  CanFrame v1;
  enc.EncodeHeartbeat(HeartbeatPayload{NodeState::kStandby, kProtocolVersion, 1000u, 0}, false, &v1);
  EXPECT_EQ(v1.data[7], 0x00);  // RC 0, reserved bits 0
  Decoded d;
  ASSERT_EQ(dec.Decode(v1, &d), DecodeResult::kOk);
  EXPECT_EQ(d.hb.link_mode, LinkMode::kPerSample);
  for (LinkMode m : {LinkMode::kSplitClassic, LinkMode::kSplitFd}) {
    HeartbeatPayload h{NodeState::kRunning, kProtocolVersionSplit, 2000u, 3, m};
    CanFrame f;
    enc.EncodeHeartbeat(h, false, &f);
    EXPECT_EQ(f.data[7] >> 4, static_cast<int>(m));
    ASSERT_EQ(dec.Decode(f, &d), DecodeResult::kOk);  // the rolling counter in the low nibble still checks
    EXPECT_EQ(d.hb.proto_version, 2);
    EXPECT_EQ(d.hb.link_mode, m);
    EXPECT_EQ(d.hb.uptime_ms, 2000u);
  }
}

TEST(BoardCodec, HeartbeatsAndFaultRoundTrip) {
  CanEncoder enc;
  CanDecoder dec;
  HeartbeatPayload h{NodeState::kRunning, kProtocolVersion, 123456789u, 17};
  for (bool board : {false, true}) {
    CanFrame f;
    enc.EncodeHeartbeat(h, board, &f);
    EXPECT_EQ(f.id, board ? id::kBoardHeartbeat : id::kCtrlHeartbeat);
    Decoded d;
    ASSERT_EQ(dec.Decode(f, &d), DecodeResult::kOk);
    EXPECT_EQ(d.kind, board ? MsgKind::kBoardHeartbeat : MsgKind::kCtrlHeartbeat);
    EXPECT_EQ(d.hb.state, NodeState::kRunning);
    EXPECT_EQ(d.hb.proto_version, kProtocolVersion);
    EXPECT_EQ(d.hb.uptime_ms, 123456789u);
    EXPECT_EQ(d.hb.rx_errors, 17);
  }
  FaultPayload fp{FaultCode::kHbTimeout, status::kTripHbTimeout | status::kTripLatched, 0xDEADBEEF};
  CanFrame f;
  enc.EncodeFault(fp, &f);
  Decoded d;
  ASSERT_EQ(dec.Decode(f, &d), DecodeResult::kOk);
  EXPECT_EQ(d.kind, MsgKind::kFault);
  EXPECT_EQ(d.fault.code, FaultCode::kHbTimeout);
  EXPECT_EQ(d.fault.status, fp.status);
  EXPECT_EQ(d.fault.sample, 0xDEADBEEFu);
}

TEST(BoardCodec, ScalingAndSaturationAtTheLimits) {
  CanEncoder enc;
  CanDecoder dec;
  MeasPayload m;
  m.i_inv_a = {65.534, -65.534, 1000.0};     // limit, -limit, above
  m.v_pcc_v = {327.67, -327.67, -1000.0};
  m.v_grid_v = {0.006, -0.004, 0.0};         // rounding to nearest
  m.v_dc_v = 700.0;                           // above 655.35
  CanFrame f[4];
  enc.EncodeMeasurement(m, Variant::kFd, f);
  EXPECT_EQ(enc.stats().saturated, 3u);
  // Raw codes on the wire.
  EXPECT_EQ(f[0].data[0], 0xFF);
  EXPECT_EQ(f[0].data[1], 0x7F);  // +32767
  EXPECT_EQ(f[0].data[2], 0x01);
  EXPECT_EQ(f[0].data[3], 0x80);  // -32767, never -32768
  Decoded d;
  ASSERT_EQ(dec.Decode(f[0], &d), DecodeResult::kOk);
  EXPECT_DOUBLE_EQ(d.meas.i_inv_a[0], 65.534);
  EXPECT_DOUBLE_EQ(d.meas.i_inv_a[1], -65.534);
  EXPECT_DOUBLE_EQ(d.meas.i_inv_a[2], 65.534);
  EXPECT_DOUBLE_EQ(d.meas.v_pcc_v[2], -327.67);
  EXPECT_NEAR(d.meas.v_grid_v[0], 0.01, 1e-12);
  EXPECT_NEAR(d.meas.v_grid_v[1], 0.0, 1e-12);
  EXPECT_NEAR(d.meas.v_dc_v, 655.35, 1e-9);
  // Negative dc-link voltage saturates at 0; modulation at +-1.
  m = {};
  m.v_dc_v = -5.0;
  enc.EncodeMeasurement(m, Variant::kFd, f);
  EXPECT_EQ(enc.stats().saturated, 4u);
  CommandPayload c;
  c.mode = RefMode::kModulation;
  c.ref = {1.5, -1.0, -2.0};
  enc.EncodeCommand(c, Variant::kClassic, f);
  EXPECT_EQ(enc.stats().saturated, 6u);
  ASSERT_EQ(dec.Decode(f[1 - 1], &d), DecodeResult::kOk);
  EXPECT_DOUBLE_EQ(d.cmd.ref[0], 1.0);
  EXPECT_DOUBLE_EQ(d.cmd.ref[1], -1.0);
  EXPECT_DOUBLE_EQ(d.cmd.ref[2], -1.0);
}

TEST(BoardCodec, WrongDlcUnknownIdAndFdMismatchAreRejectedAndCounted) {
  CanEncoder enc;
  CanDecoder dec;
  CanFrame f;
  HeartbeatPayload h;
  enc.EncodeHeartbeat(h, true, &f);
  Decoded d;
  CanFrame bad = f;
  bad.len = 7;
  EXPECT_EQ(dec.Decode(bad, &d), DecodeResult::kBadLength);
  bad = f;
  bad.fd = true;  // right length, wrong frame format
  EXPECT_EQ(dec.Decode(bad, &d), DecodeResult::kBadLength);
  bad = f;
  bad.id = 0x7FF;
  EXPECT_EQ(dec.Decode(bad, &d), DecodeResult::kUnknownId);
  CanFrame m[4];
  enc.EncodeMeasurement(MeasPayload{}, Variant::kFd, m);
  m[0].len = 24;
  EXPECT_EQ(dec.Decode(m[0], &d), DecodeResult::kBadLength);
  EXPECT_EQ(dec.stats().bad_length, 3u);
  EXPECT_EQ(dec.stats().unknown_id, 1u);
  EXPECT_EQ(d.kind, MsgKind::kNone);
  // The original is still accepted: rejected frames do not advance the counter state.
  EXPECT_EQ(dec.Decode(f, &d), DecodeResult::kOk);
}

TEST(BoardCodec, RepeatedOldAndSkippedCountersAreHandledAndCounted) {
  CanEncoder enc;
  CanDecoder dec;
  CommandPayload c;
  std::array<CanFrame, 12> f{};
  for (auto& fr : f) enc.EncodeCommand(c, Variant::kFd, &fr);  // counters 0..11
  Decoded d;
  EXPECT_EQ(dec.Decode(f[0], &d), DecodeResult::kOk);
  EXPECT_EQ(dec.Decode(f[0], &d), DecodeResult::kRepeated);    // the same frame again
  EXPECT_EQ(dec.Decode(f[1], &d), DecodeResult::kOk);
  EXPECT_EQ(dec.Decode(f[4], &d), DecodeResult::kOk);          // 2 and 3 lost
  EXPECT_EQ(dec.stats().lost_frames, 2u);
  EXPECT_EQ(dec.Decode(f[2], &d), DecodeResult::kBadCounter);  // late / out of order
  EXPECT_EQ(dec.Decode(f[5], &d), DecodeResult::kOk);
  EXPECT_EQ(dec.stats().repeated, 1u);
  EXPECT_EQ(dec.stats().bad_counter, 1u);
  // A jump of 8 or more (a restarted sender) is rejected; the next frame in sequence after the
  // rejected one is accepted again (resynchronisation costs one frame).
  CanFrame far = f[5];
  auto set_rc = [&](int rc) { far.data[7] = static_cast<std::uint8_t>((far.data[7] & 0xF0) | (rc & 0x0F)); };
  set_rc(5 + 8);
  EXPECT_EQ(dec.Decode(far, &d), DecodeResult::kBadCounter);
  set_rc(5 + 9);
  EXPECT_EQ(dec.Decode(far, &d), DecodeResult::kOk);
  EXPECT_EQ(dec.stats().bad_counter, 2u);
  set_rc(5 + 9);
  EXPECT_EQ(dec.Decode(far, &d), DecodeResult::kRepeated);
  set_rc(5 + 10);
  EXPECT_EQ(dec.Decode(far, &d), DecodeResult::kOk);
}

TEST(BoardCodec, IncompleteClassicGroupIsDroppedAndCounted) {
  CanEncoder enc;
  CanDecoder dec;
  std::array<CanFrame, 4> first{}, a{}, b{};
  enc.EncodeMeasurement(SampleMeas(9), Variant::kClassic, first.data());
  enc.EncodeMeasurement(SampleMeas(10), Variant::kClassic, a.data());
  enc.EncodeMeasurement(SampleMeas(11), Variant::kClassic, b.data());
  Decoded d;
  for (const CanFrame& f : first) dec.Decode(f, &d);
  EXPECT_EQ(d.meas.sample, 9u);
  EXPECT_EQ(dec.Decode(a[0], &d), DecodeResult::kPartial);
  EXPECT_EQ(dec.Decode(a[1], &d), DecodeResult::kPartial);
  // a[2], a[3] lost; group 11 arrives complete.
  for (int k = 0; k < 3; ++k) EXPECT_EQ(dec.Decode(b[k], &d), DecodeResult::kPartial);
  EXPECT_EQ(dec.Decode(b[3], &d), DecodeResult::kOk);
  EXPECT_EQ(d.meas.sample, 11u);
  EXPECT_EQ(dec.stats().incomplete_groups, 1u);
  EXPECT_EQ(dec.stats().lost_frames, 2u);  // MEAS_VGRID and MEAS_STATUS skipped one counter each
}

TEST(BoardCodec, ExtendCounterWidensAcrossWraps) {
  EXPECT_EQ(ExtendCounter(0, 5, 16), 5u);
  EXPECT_EQ(ExtendCounter(0xFFFF, 0x0001, 16), 0x10001u);
  EXPECT_EQ(ExtendCounter(0x10001, 0xFFFF, 16), 0xFFFFu);  // one behind, across the wrap
  EXPECT_EQ(ExtendCounter(0x1FFFFFF, 0x000002, 24), 0x2000002u);
  EXPECT_EQ(ExtendCounter(0x1FFFFFFFF, 3, 32), 0x200000003u);
  EXPECT_EQ(ExtendCounter(100, 100, 8), 100u);
}

}  // namespace
}  // namespace svoc::board
