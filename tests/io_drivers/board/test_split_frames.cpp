// Protocol v2's split frames (io_drivers/board/core/split_frames.hpp, docs/BOARD_PROTOCOL.md section 9):
// round trips within half an LSB of the fixed scalings, saturation counted, each rejection class
// (CRC, repeated, old counter, incomplete group, mixed group, another message's payload, length / FD
// flag) detected by its own counter, every single-bit flip caught, n0 widened across the 16-bit wrap,
// the split's bus frames (SplitFrames) against hand-computed lengths, and no heap use.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "io_drivers/board/bus_budget.hpp"
#include "io_drivers/board/split_can.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::board::core {
namespace {

constexpr float kKpV = 0.25f;  // config/svoc.toml [control] kp_v
constexpr SplitVariant kVariants[] = {SplitVariant::kClassic, SplitVariant::kFd};

// Half an LSB plus the float32 rounding of the quantiser's division and the decoder's product
// (2 u |x|, u = 2^-24) — both far below the LSB.
double HalfLsb(double lsb, double x) { return 0.5 * lsb + 2.0 * std::fabs(x) / 16777216.0 + 1e-12; }

SplitReference MakeReference(std::mt19937& rng, uint64_t n0) {
  std::uniform_real_distribution<float> v(-320.0f, 320.0f), a(-65.0f, 65.0f), s(0.0f, 1.0f), w(0.0f, 650.0f);
  SplitReference r;
  r.valid_from = n0;
  r.omega_rad_s = w(rng);
  for (PhaseReference& p : r.ph) {
    p.v_re = v(rng);
    p.v_im = v(rng);
    p.a_re = a(rng);
    p.a_im = a(rng);
    p.kp_v_s = kKpV * s(rng);
  }
  r.gate_enable = (n0 & 1) != 0;
  return r;
}

SplitMeasurement MakeMeasurement(std::mt19937& rng, uint32_t k) {
  std::uniform_real_distribution<float> v(-320.0f, 320.0f), i(-65.0f, 65.0f), dc(0.0f, 655.0f);
  SplitMeasurement m;
  m.k = k;
  for (int x = 0; x < 3; ++x) {
    m.v_pcc[x] = {v(rng), v(rng)};
    m.i_inv[x] = {i(rng), i(rng)};
    m.v_grid[x] = {v(rng), v(rng)};
  }
  m.v_dc_v = dc(rng);
  m.status = static_cast<uint16_t>(rng());
  return m;
}

// Feeds frames[0..n) and returns the last result.
SplitRx Feed(SplitDecoder& d, const SplitFrame* f, int n, uint64_t now = 0) {
  SplitRx r = SplitRx::kIgnored;
  for (int j = 0; j < n; ++j) r = d.OnFrame(f[j], now);
  return r;
}

TEST(SplitFrames, CrcIsCcittFalseWithItsCheckValue) {
  const uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(SplitCrc16(check, 9), 0x29B1);
}

TEST(SplitFrames, ReferenceRoundTripsWithinHalfAnLsbOnEveryFieldClassicAndFd) {
  std::mt19937 rng(1);
  for (SplitVariant v : kVariants) {
    SplitEncoder enc;
    SplitDecoder dec(kKpV);
    SplitFrame f[kSplitRefFrames];
    for (int t = 0; t < 500; ++t) {
      const uint64_t now = 1000 + 37 * static_cast<uint64_t>(t);
      const SplitReference r = MakeReference(rng, now + 38);
      const int n = enc.EncodeReference(r, kKpV, v, f);
      ASSERT_EQ(n, v == SplitVariant::kFd ? 1 : kSplitRefFrames);
      ASSERT_EQ(Feed(dec, f, n, now), SplitRx::kReference) << "variant " << static_cast<int>(v) << " t " << t;
      const SplitReference& d = dec.reference();
      EXPECT_EQ(d.valid_from, r.valid_from);
      EXPECT_EQ(d.gate_enable, r.gate_enable);
      EXPECT_NEAR(d.omega_rad_s, r.omega_rad_s, HalfLsb(0.01, r.omega_rad_s));
      for (int x = 0; x < 3; ++x) {
        EXPECT_NEAR(d.ph[x].v_re, r.ph[x].v_re, HalfLsb(0.01, r.ph[x].v_re));
        EXPECT_NEAR(d.ph[x].v_im, r.ph[x].v_im, HalfLsb(0.01, r.ph[x].v_im));
        EXPECT_NEAR(d.ph[x].a_re, r.ph[x].a_re, HalfLsb(0.002, r.ph[x].a_re));
        EXPECT_NEAR(d.ph[x].a_im, r.ph[x].a_im, HalfLsb(0.002, r.ph[x].a_im));
        // s in 1/255 steps: kp_v_s within kp_v / 510.
        EXPECT_NEAR(d.ph[x].kp_v_s, r.ph[x].kp_v_s, kKpV * HalfLsb(1.0 / 255.0, 1.0));
      }
    }
    EXPECT_EQ(enc.saturated(), 0u);
    EXPECT_EQ(dec.counters().rejected(), 0u);
    EXPECT_EQ(dec.counters().lost, 0u);
  }
}

TEST(SplitFrames, MeasurementRoundTripsWithinHalfAnLsbOnEveryFieldClassicAndFd) {
  std::mt19937 rng(2);
  for (SplitVariant v : kVariants) {
    SplitEncoder enc;
    SplitDecoder dec;
    SplitFrame f[kSplitMeasFrames];
    for (int t = 0; t < 500; ++t) {
      const SplitMeasurement m = MakeMeasurement(rng, 4294967000u + 35u * static_cast<uint32_t>(t));  // wraps
      const int n = enc.EncodeMeasurement(m, v, f);
      ASSERT_EQ(n, v == SplitVariant::kFd ? 1 : kSplitMeasFrames);
      ASSERT_EQ(Feed(dec, f, n), SplitRx::kMeasurement);
      const SplitMeasurement& d = dec.measurement();
      EXPECT_EQ(d.k, m.k);
      EXPECT_EQ(d.status, m.status);
      EXPECT_NEAR(d.v_dc_v, m.v_dc_v, HalfLsb(0.01, m.v_dc_v));
      for (int x = 0; x < 3; ++x) {
        EXPECT_NEAR(d.v_pcc[x].re, m.v_pcc[x].re, HalfLsb(0.01, m.v_pcc[x].re));
        EXPECT_NEAR(d.v_pcc[x].im, m.v_pcc[x].im, HalfLsb(0.01, m.v_pcc[x].im));
        EXPECT_NEAR(d.i_inv[x].re, m.i_inv[x].re, HalfLsb(0.002, m.i_inv[x].re));
        EXPECT_NEAR(d.i_inv[x].im, m.i_inv[x].im, HalfLsb(0.002, m.i_inv[x].im));
        EXPECT_NEAR(d.v_grid[x].re, m.v_grid[x].re, HalfLsb(0.01, m.v_grid[x].re));
        EXPECT_NEAR(d.v_grid[x].im, m.v_grid[x].im, HalfLsb(0.01, m.v_grid[x].im));
      }
    }
    EXPECT_EQ(enc.saturated(), 0u);
    EXPECT_EQ(dec.counters().rejected(), 0u);
  }
}

TEST(SplitFrames, OutOfRangeFieldsSaturateSymmetricallyAndAreCounted) {
  SplitEncoder enc;
  SplitDecoder dec(kKpV);
  SplitFrame f[kSplitMeasFrames];
  SplitReference r;
  r.omega_rad_s = -1.0f;        // below uint16's 0
  r.ph[0].v_re = -400.0f;       // below -327.67 V
  r.ph[1].a_im = 70.0f;         // above 65.534 A
  r.ph[2].kp_v_s = 2.0f * kKpV; // s = 2 > 1
  ASSERT_EQ(Feed(dec, f, enc.EncodeReference(r, kKpV, SplitVariant::kFd, f)), SplitRx::kReference);
  EXPECT_EQ(enc.saturated(), 1u);  // one message with saturated fields
  EXPECT_FLOAT_EQ(dec.reference().omega_rad_s, 0.0f);
  EXPECT_FLOAT_EQ(dec.reference().ph[0].v_re, -327.67f);  // -32767, never -32768
  EXPECT_FLOAT_EQ(dec.reference().ph[1].a_im, 65.534f);
  EXPECT_FLOAT_EQ(dec.reference().ph[2].kp_v_s, kKpV);
  EXPECT_EQ(dec.reference_scale_raw(2), 255);

  SplitMeasurement m;
  m.v_dc_v = 700.0f;  // above 655.35 V
  m.i_inv[2].re = -std::numeric_limits<float>::infinity();
  m.v_grid[1].im = std::numeric_limits<float>::quiet_NaN();  // not finite: 0, counted
  ASSERT_EQ(Feed(dec, f, enc.EncodeMeasurement(m, SplitVariant::kClassic, f)), SplitRx::kMeasurement);
  EXPECT_EQ(enc.saturated(), 2u);
  EXPECT_FLOAT_EQ(dec.measurement().v_dc_v, 655.35f);
  EXPECT_FLOAT_EQ(dec.measurement().i_inv[2].re, -65.534f);
  EXPECT_FLOAT_EQ(dec.measurement().v_grid[1].im, 0.0f);
  // A value that rounds to the top code is not a saturation.
  SplitMeasurement edge;
  edge.v_pcc[0].re = 327.669f;
  ASSERT_EQ(Feed(dec, f, enc.EncodeMeasurement(edge, SplitVariant::kFd, f)), SplitRx::kMeasurement);
  EXPECT_FLOAT_EQ(dec.measurement().v_pcc[0].re, 327.67f);
  EXPECT_EQ(enc.saturated(), 2u);
}

TEST(SplitFrames, ACorruptedByteFailsTheCrcAndNothingIsDecoded) {
  for (SplitVariant v : kVariants) {
    SplitEncoder enc;
    SplitDecoder dec;
    SplitFrame f[kSplitMeasFrames];
    SplitMeasurement m;
    m.k = 77;
    const int n = enc.EncodeMeasurement(m, v, f);
    f[n - 1].data[3] ^= 0x5A;
    EXPECT_EQ(Feed(dec, f, n), SplitRx::kCrc);
    EXPECT_EQ(dec.counters().crc, 1u);
    EXPECT_EQ(dec.counters().rejected(), 1u);
    EXPECT_EQ(dec.counters().measurements, 0u);
  }
}

TEST(SplitFrames, EverySingleBitFlipInAnyFrameOfEitherMessageIsCaught) {
  std::mt19937 rng(3);
  int flips = 0;
  for (SplitVariant v : kVariants) {
    for (int msg = 0; msg < 2; ++msg) {
      SplitEncoder enc;
      SplitFrame good[kSplitMeasFrames];
      const int n = msg == 0 ? enc.EncodeReference(MakeReference(rng, 500), kKpV, v, good)
                             : enc.EncodeMeasurement(MakeMeasurement(rng, 500), v, good);
      for (int j = 0; j < n; ++j) {
        for (int bit = 0; bit < 8 * good[j].len; ++bit) {
          SplitFrame f[kSplitMeasFrames];
          for (int q = 0; q < n; ++q) f[q] = good[q];
          f[j].data[bit / 8] = static_cast<uint8_t>(f[j].data[bit / 8] ^ (1u << (bit % 8)));
          SplitDecoder dec(kKpV);
          EXPECT_EQ(Feed(dec, f, n), SplitRx::kCrc) << "msg " << msg << " frame " << j << " bit " << bit;
          ++flips;
        }
      }
    }
  }
  EXPECT_EQ(flips, 8 * (kSplitRefStreamLen + kSplitMeasStreamLen + 2 * kSplitFdLen));
}

TEST(SplitFrames, ARepeatedGroupIsRejectedAsRepeated) {
  for (SplitVariant v : kVariants) {
    SplitEncoder enc;
    SplitDecoder dec(kKpV);
    SplitFrame f[kSplitRefFrames];
    SplitReference r;
    r.valid_from = 100;
    const int n = enc.EncodeReference(r, kKpV, v, f);
    ASSERT_EQ(Feed(dec, f, n, 90), SplitRx::kReference);
    EXPECT_EQ(Feed(dec, f, n, 91), SplitRx::kRepeated);  // the same group again (stale, duplicated)
    EXPECT_EQ(dec.counters().repeated, 1u);
    EXPECT_EQ(dec.counters().rejected(), 1u);
    EXPECT_EQ(dec.counters().references, 1u);
  }
}

TEST(SplitFrames, AnOldCounterIsRejectedAndTheNextInSequenceAfterItResynchronises) {
  SplitEncoder enc;
  SplitDecoder dec;
  SplitFrame f[40][kSplitMeasFrames];
  for (int g = 0; g < 40; ++g) {
    SplitMeasurement m;
    m.k = static_cast<uint32_t>(g);
    enc.EncodeMeasurement(m, SplitVariant::kFd, f[g]);
  }
  ASSERT_EQ(dec.OnFrame(f[20][0]), SplitRx::kMeasurement);
  EXPECT_EQ(dec.OnFrame(f[3][0]), SplitRx::kBadCounter);  // delta 239: old / out of order
  EXPECT_EQ(dec.counters().bad_counter, 1u);
  EXPECT_EQ(dec.OnFrame(f[4][0]), SplitRx::kMeasurement);  // follows the rejected one: a restarted sender
  EXPECT_EQ(dec.measurement().k, 4u);
  EXPECT_EQ(dec.OnFrame(f[5][0]), SplitRx::kMeasurement);
  EXPECT_EQ(dec.counters().rejected(), 1u);
  EXPECT_EQ(dec.counters().lost, 0u);
}

TEST(SplitFrames, LostGroupsAreCountedFromTheCounterGap) {
  SplitEncoder enc;
  SplitDecoder dec(kKpV);
  SplitFrame f[10][kSplitRefFrames];
  for (int g = 0; g < 10; ++g) {
    SplitReference r;
    r.valid_from = static_cast<uint64_t>(10 * g);
    enc.EncodeReference(r, kKpV, SplitVariant::kClassic, f[g]);
  }
  ASSERT_EQ(Feed(dec, f[0], kSplitRefFrames), SplitRx::kReference);
  ASSERT_EQ(Feed(dec, f[4], kSplitRefFrames), SplitRx::kReference);  // 1, 2, 3 lost
  EXPECT_EQ(dec.counters().lost, 3u);
  EXPECT_EQ(dec.counters().rejected(), 0u);
}

TEST(SplitFrames, AnIncompleteClassicGroupIsDroppedAndCounted) {
  SplitEncoder enc;
  SplitDecoder dec;
  SplitFrame a[kSplitMeasFrames], b[kSplitMeasFrames];
  SplitMeasurement m;
  m.k = 1;
  enc.EncodeMeasurement(m, SplitVariant::kClassic, a);
  m.k = 2;
  enc.EncodeMeasurement(m, SplitVariant::kClassic, b);
  // a's frame 3 is lost: frame 4 does not continue the group (dropped, counted), a's frame 5 is out of group.
  for (int j = 0; j < kSplitMeasFrames; ++j) {
    if (j == 3) continue;
    const SplitRx r = dec.OnFrame(a[j]);
    EXPECT_EQ(r, j < 3 ? SplitRx::kPending : SplitRx::kOutOfGroup) << j;
  }
  EXPECT_EQ(dec.counters().incomplete_groups, 1u);
  EXPECT_EQ(dec.counters().out_of_group, 2u);
  EXPECT_EQ(dec.counters().measurements, 0u);
  // A new group starting before the previous one is complete drops that one too, and is decoded.
  EXPECT_EQ(Feed(dec, b, 2), SplitRx::kPending);
  EXPECT_EQ(Feed(dec, b, kSplitMeasFrames), SplitRx::kMeasurement);
  EXPECT_EQ(dec.measurement().k, 2u);
  EXPECT_EQ(dec.counters().incomplete_groups, 2u);
}

TEST(SplitFrames, AGroupMixedFromTwoExchangesFailsTheCrc) {
  SplitEncoder enc;
  SplitDecoder dec(kKpV);
  std::mt19937 rng(4);
  SplitFrame a[kSplitRefFrames], b[kSplitRefFrames];
  enc.EncodeReference(MakeReference(rng, 10), kKpV, SplitVariant::kClassic, a);
  enc.EncodeReference(MakeReference(rng, 20), kKpV, SplitVariant::kClassic, b);
  // Frames 0..2 of exchange a, 3..4 of exchange b (a's tail and b's head lost): a complete-looking group.
  SplitFrame mixed[kSplitRefFrames] = {a[0], a[1], a[2], b[3], b[4]};
  EXPECT_EQ(Feed(dec, mixed, kSplitRefFrames), SplitRx::kCrc);
  EXPECT_EQ(dec.counters().crc, 1u);
  EXPECT_EQ(dec.counters().references, 0u);
}

TEST(SplitFrames, AnotherMessagesPayloadUnderThisIdFailsTheCrcThroughTheDataId) {
  // The FD measurement and reference are both 48 bytes: a gateway routing the measurement's payload
  // under the reference's id (or a node sending with the wrong id) is caught by the data id in the CRC.
  SplitEncoder enc;
  SplitDecoder dec(kKpV);
  SplitFrame f[1];
  SplitMeasurement m;
  enc.EncodeMeasurement(m, SplitVariant::kFd, f);
  f[0].id = split_id::kRefFd;
  EXPECT_EQ(dec.OnFrame(f[0]), SplitRx::kCrc);
  // The classic reference's bytes sent as the FD reference (same layout, other data id).
  SplitFrame c[kSplitRefFrames];
  SplitReference r;
  enc.EncodeReference(r, kKpV, SplitVariant::kClassic, c);
  SplitFrame fd;
  fd.id = split_id::kRefFd;
  fd.fd = true;
  fd.len = kSplitFdLen;
  for (int j = 0; j < kSplitRefFrames; ++j)
    for (int b = 0; b < 8; ++b) fd.data[8 * j + b] = c[j].data[b];
  EXPECT_EQ(dec.OnFrame(fd), SplitRx::kCrc);
  EXPECT_EQ(dec.counters().crc, 2u);
  EXPECT_EQ(dec.counters().references, 0u);
}

TEST(SplitFrames, AWrongLengthOrFdFlagIsRejected) {
  SplitEncoder enc;
  SplitDecoder dec;
  SplitFrame f[kSplitMeasFrames];
  enc.EncodeMeasurement(SplitMeasurement{}, SplitVariant::kClassic, f);
  SplitFrame short_frame = f[0];
  short_frame.len = 7;
  EXPECT_EQ(dec.OnFrame(short_frame), SplitRx::kBadLength);
  SplitFrame as_fd = f[0];
  as_fd.fd = true;
  EXPECT_EQ(dec.OnFrame(as_fd), SplitRx::kBadLength);
  enc.EncodeMeasurement(SplitMeasurement{}, SplitVariant::kFd, f);
  SplitFrame fd32 = f[0];
  fd32.len = 32;
  EXPECT_EQ(dec.OnFrame(fd32), SplitRx::kBadLength);
  SplitFrame fd_as_classic = f[0];
  fd_as_classic.fd = false;
  EXPECT_EQ(dec.OnFrame(fd_as_classic), SplitRx::kBadLength);
  EXPECT_EQ(dec.counters().bad_length, 4u);
  EXPECT_EQ(dec.counters().rejected(), 4u);
}

TEST(SplitFrames, OtherIdsAreIgnoredNotCounted) {
  SplitDecoder dec;
  SplitFrame f;
  f.len = 8;
  for (uint32_t id : {0x080u, 0x090u, 0x091u, 0x100u, 0x113u, 0x120u, 0x145u, 0x156u, 0x7FFu}) {
    f.id = id;
    EXPECT_EQ(dec.OnFrame(f), SplitRx::kIgnored) << id;
  }
  EXPECT_EQ(dec.counters().rejected(), 0u);
}

TEST(SplitFrames, N0IsWidenedAgainstTheBoardSampleCounterAcrossThe16BitWrap) {
  EXPECT_EQ(WidenSample16(65530, 4), 65540u);          // n0 just past the wrap, board just before it
  EXPECT_EQ(WidenSample16(65540, 65530 & 0xFFFF), 65530u);  // n0 just before, board just past
  EXPECT_EQ(WidenSample16(10, 65530), 65530u);          // never below 0 near start-up
  EXPECT_EQ(WidenSample16(3 * 65536 + 100, 140), 3u * 65536 + 140);
  EXPECT_EQ(WidenSample16(3 * 65536 + 100, 60), 3u * 65536 + 60);  // an old n0 stays old
  EXPECT_EQ(WidenSample32(4294967290u, 5u), 4294967301u);
  // Through the codec: the board at 131070 receives a reference valid from 131110 (low 16 bits 38).
  SplitEncoder enc;
  SplitDecoder dec(kKpV);
  SplitFrame f[kSplitRefFrames];
  SplitReference r;
  r.valid_from = 131110;
  ASSERT_EQ(Feed(dec, f, enc.EncodeReference(r, kKpV, SplitVariant::kClassic, f), 131070), SplitRx::kReference);
  EXPECT_EQ(dec.reference().valid_from, 131110u);
}

TEST(SplitFrames, EncodeAndDecodeDoNotAllocate) {
  SplitEncoder enc;
  SplitDecoder dec(kKpV);
  SplitFrame f[kSplitMeasFrames];
  SplitReference r;
  SplitMeasurement m;
  svoc::test::MallocGuard guard;
  for (int t = 0; t < 100; ++t) {
    for (SplitVariant v : kVariants) {
      Feed(dec, f, enc.EncodeReference(r, kKpV, v, f));
      Feed(dec, f, enc.EncodeMeasurement(m, v, f));
    }
  }
  EXPECT_EQ(guard.Count(), 0u);
  EXPECT_EQ(dec.counters().references, 200u);
  EXPECT_EQ(dec.counters().measurements, 200u);
}

// Frame lengths by hand (docs/BOARD_PROTOCOL.md section 6): classic 8 B = 135 bits stuffed; FD 48 B =
// stuff(22 + 384) = 406 + 101 = 507, + CRC-21 field 33 + 12 = 552 bits, of which 33 at the nominal rate.
TEST(SplitBudget, SplitFramesAreTheExchangeGroupsAndTheHeartbeatsWithTheirRealLengths) {
  const auto classic = SplitFrames(LinkKind::kClassic);
  ASSERT_EQ(classic.size(), 4u);
  BusConfig c;
  c.kind = LinkKind::kClassic;
  c.nominal_bps = 1e6;
  const auto rc = ComputeBudget(c, 500.0, classic);
  EXPECT_NEAR(rc.exchange_time_s, 11 * 135e-6, 1e-12);
  EXPECT_NEAR(rc.periodic_load, 2 * 100 * 135e-6, 1e-12);
  EXPECT_NEAR(rc.max_rate_hz, (0.8 - 0.027) / 1485e-6, 1e-6);  // 520.5 Hz
  EXPECT_EQ(rc.min_divider_20k, 39);                           // 512.8 Hz
  EXPECT_TRUE(rc.ok);
  BusConfig fd;
  fd.kind = LinkKind::kFd;
  fd.nominal_bps = 1e6;
  fd.data_bps = 5e6;
  EXPECT_EQ(CanFdFrameBits(kSplitFdLen, true), 552);
  const auto rf = ComputeBudget(fd, 2000.0, SplitFrames(LinkKind::kFd));
  EXPECT_NEAR(rf.exchange_time_s, 2 * (33e-6 + 519 / 5e6), 1e-12);  // 273.6 us
  EXPECT_TRUE(SplitFrames(LinkKind::kSerial).empty());
  EXPECT_TRUE(SplitFrames(LinkKind::kVcan).empty());
}

}  // namespace
}  // namespace svoc::board::core

namespace svoc::board {
namespace {

// The host side: the core's frames through SocketCAN's CanFrame and back (split_can.hpp).
TEST(SplitCan, TheCoresFramesPassThroughTheHostsCanFramesUnchangedFdWithBitRateSwitch) {
  core::SplitEncoder enc;
  core::SplitDecoder dec(0.25f);
  core::SplitFrame f[core::kSplitRefFrames];
  core::SplitReference r;
  r.valid_from = 1234;
  r.omega_rad_s = 314.16f;
  r.ph[1].v_re = 70.71f;
  r.gate_enable = true;
  for (core::SplitVariant v : {core::SplitVariant::kClassic, core::SplitVariant::kFd}) {
    const int n = enc.EncodeReference(r, 0.25f, v, f);
    core::SplitRx rx = core::SplitRx::kIgnored;
    for (int j = 0; j < n; ++j) {
      const CanFrame c = ToCanFrame(f[j]);
      EXPECT_EQ(c.id, f[j].id);
      EXPECT_EQ(c.fd, v == core::SplitVariant::kFd);
      EXPECT_EQ(c.brs, v == core::SplitVariant::kFd);
      rx = dec.OnFrame(FromCanFrame(c), 1200);
    }
    ASSERT_EQ(rx, core::SplitRx::kReference);
    EXPECT_EQ(dec.reference().valid_from, 1234u);
    EXPECT_FLOAT_EQ(dec.reference().ph[1].v_re, 70.71f);
    EXPECT_TRUE(dec.reference().gate_enable);
  }
  CanFrame too_long;
  too_long.id = core::split_id::kMeasFd;
  too_long.fd = true;
  too_long.len = 200;  // not a CAN length: cut to 64, then rejected by the decoder's length check
  EXPECT_EQ(dec.OnFrame(FromCanFrame(too_long)), core::SplitRx::kBadLength);
}

}  // namespace
}  // namespace svoc::board
