// The split control's link (io_drivers/board/split_budget.hpp): the exchange rate and the delay D from
// the frame lengths (docs/CONTROL_DESIGN.md section 13.5), the link specification, the wire's
// quantisation of the split messages.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io_drivers/board/split_budget.hpp"

namespace svoc::board {
namespace {

BusConfig Classic(double bps) {
  BusConfig c;
  c.kind = LinkKind::kClassic;
  c.nominal_bps = bps;
  return c;
}
BusConfig Fd(double nom, double data) {
  BusConfig c;
  c.kind = LinkKind::kFd;
  c.nominal_bps = nom;
  c.data_bps = data;
  return c;
}

TEST(SplitBudget, ClassicOneMegabitExchangesAt20kHzOver35WithADelayOf38Samples) {
  const SplitExchange e = ChooseSplitExchange(Classic(1e6), DefaultSplitFrames(LinkKind::kClassic));
  ASSERT_TRUE(e.ok) << e.reason;
  // An 8-byte classic frame is 135 bits worst case (stuffed, with intermission): 135 us at 1 Mbit/s.
  // 10 frames per exchange = 1350 us, heartbeats 2 x 100 Hz x 135 us = 2.7 % load: the rate at 80 %
  // is (0.8 - 0.027) / 1350 us = 572.6 Hz, so 20 kHz / 35 = 571.4 Hz.
  EXPECT_EQ(e.divider, 35);
  EXPECT_NEAR(e.rate_hz, 20000.0 / 35.0, 1e-9);
  EXPECT_LE(e.load, 0.8);
  EXPECT_GT(ComputeBudget(Classic(1e6), 20000.0 / 34.0, DefaultSplitFrames(LinkKind::kClassic)).load, 0.8);
  // Latency = 135 (frame in progress) + 6 x 135 + 250 (host) + 135 + 4 x 135 = 1870 us; D = 38.
  EXPECT_NEAR(e.latency_s, 1870e-6, 1e-9);
  EXPECT_EQ(e.delay_samples, 38);
}

TEST(SplitBudget, FdOneFiveExchangesAt20kHzOver7AndHalfAMegabitClassicOver73) {
  const SplitExchange fd = ChooseSplitExchange(Fd(1e6, 5e6), DefaultSplitFrames(LinkKind::kFd));
  ASSERT_TRUE(fd.ok) << fd.reason;
  EXPECT_EQ(fd.divider, 7);
  EXPECT_EQ(fd.delay_samples, static_cast<int>(std::ceil(fd.latency_s / 50e-6 - 1e-9)));
  EXPECT_EQ(fd.delay_samples, 16);
  // The latency is the longest frame twice, both directions' frames and the host's 250 us.
  double up = 0, down = 0, longest = 0;
  for (const BusFrame& f : DefaultSplitFrames(LinkKind::kFd)) {
    longest = std::max(longest, FrameTimeS(Fd(1e6, 5e6), f));
    (f.direction == 0 ? up : down) += FrameTimeS(Fd(1e6, 5e6), f) * f.per_exchange;
  }
  EXPECT_NEAR(fd.latency_s, 2 * longest + up + down + 250e-6, 1e-12);
  const SplitExchange c500 = ChooseSplitExchange(Classic(500e3), DefaultSplitFrames(LinkKind::kClassic));
  ASSERT_TRUE(c500.ok);
  EXPECT_EQ(c500.divider, 73);
  EXPECT_EQ(c500.delay_samples, 70);  // 3490 us
  const SplitExchange fd28 = ChooseSplitExchange(Fd(2e6, 8e6), DefaultSplitFrames(LinkKind::kFd));
  ASSERT_TRUE(fd28.ok);
  EXPECT_EQ(fd28.divider, 4);
}

TEST(SplitBudget, RefusesVcanAndABusWhoseHeartbeatsAloneExceedTheLoad) {
  BusConfig v;
  v.kind = LinkKind::kVcan;
  const SplitExchange e = ChooseSplitExchange(v, DefaultSplitFrames(LinkKind::kClassic));
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.reason.find("vcan"), std::string::npos) << e.reason;
  std::vector<BusFrame> frames = DefaultSplitFrames(LinkKind::kClassic);
  frames[2].rate_hz = 1e5;  // 100 kHz of heartbeats
  const SplitExchange h = ChooseSplitExchange(Classic(1e6), frames);
  EXPECT_FALSE(h.ok);
  EXPECT_NE(h.reason.find("periodic"), std::string::npos) << h.reason;
}

TEST(SplitLink, ParsesTheStandardFormsAndRefusesOthersNamingTheAllowedForms) {
  LinkSpec s;
  std::string err;
  ASSERT_TRUE(ParseLinkSpec("per-sample", &s, &err));
  EXPECT_FALSE(s.split);
  ASSERT_TRUE(ParseLinkSpec("can:500k", &s, &err));
  EXPECT_TRUE(s.split);
  EXPECT_EQ(s.bus.kind, LinkKind::kClassic);
  EXPECT_DOUBLE_EQ(s.bus.nominal_bps, 500e3);
  ASSERT_TRUE(ParseLinkSpec("canfd:2M/8M", &s, &err));
  EXPECT_EQ(s.bus.kind, LinkKind::kFd);
  EXPECT_DOUBLE_EQ(s.bus.nominal_bps, 2e6);
  EXPECT_DOUBLE_EQ(s.bus.data_bps, 8e6);
  for (const char* bad : {"can:2M", "can:1m", "canfd:1M", "canfd:5M/1M", "can", "serial:1M", "canfd:1M/3M", ""}) {
    err.clear();
    EXPECT_FALSE(ParseLinkSpec(bad, &s, &err)) << bad;
    EXPECT_NE(err.find("allowed forms"), std::string::npos) << bad;
    EXPECT_NE(err.find("canfd:<nominal>/<data>"), std::string::npos) << bad;
  }
}

TEST(SplitWire, TheReferencesQuantisationErrorIsWithinHalfAnLsbAndSaturatesSymmetrically) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> v(-320.0, 320.0), a(-60.0, 60.0), s(0.0, 1.0), w(0.0, 600.0);
  const float kp_v = 0.35f;
  for (int n = 0; n < 20000; ++n) {
    SplitReferenceMsg m;
    m.valid_from = 123456 + static_cast<std::uint64_t>(n);
    m.omega_rad_s = w(rng);
    for (int x = 0; x < 3; ++x) {
      m.v_re[x] = v(rng);
      m.v_im[x] = v(rng);
      m.a_re[x] = a(rng);
      m.a_im[x] = a(rng);
      m.scale[x] = s(rng);
    }
    const core::SplitReference q = QuantizeSplitReference(m, kp_v, m.valid_from - 40);
    EXPECT_EQ(q.valid_from, m.valid_from);
    // float32 of the decoded value adds at most half a float ulp of it (< 2e-5 V at 320 V).
    EXPECT_LE(std::abs(q.omega_rad_s - m.omega_rad_s), 0.5 * kSplitOmegaLsb + 1e-4);
    for (int x = 0; x < 3; ++x) {
      EXPECT_LE(std::abs(q.ph[x].v_re - m.v_re[x]), 0.5 * kSplitVoltLsb + 2e-5);
      EXPECT_LE(std::abs(q.ph[x].v_im - m.v_im[x]), 0.5 * kSplitVoltLsb + 2e-5);
      EXPECT_LE(std::abs(q.ph[x].a_re - m.a_re[x]), 0.5 * kSplitAmpLsb + 4e-6);
      EXPECT_LE(std::abs(q.ph[x].a_im - m.a_im[x]), 0.5 * kSplitAmpLsb + 4e-6);
      EXPECT_LE(std::abs(q.ph[x].kp_v_s - kp_v * m.scale[x]), kp_v * 0.5 / kSplitScaleSteps + 1e-7);
    }
  }
  SplitReferenceMsg big;
  big.v_re[0] = 1e6;
  big.v_re[1] = -1e6;
  big.a_re[0] = -1e6;
  big.scale[0] = 2.0;
  big.scale[1] = -1.0;
  big.omega_rad_s = 1e6;
  const core::SplitReference q = QuantizeSplitReference(big, kp_v, 0);
  EXPECT_FLOAT_EQ(q.ph[0].v_re, static_cast<float>(32767 * kSplitVoltLsb));
  EXPECT_FLOAT_EQ(q.ph[1].v_re, static_cast<float>(-32767 * kSplitVoltLsb));  // -32768 never used
  EXPECT_FLOAT_EQ(q.ph[0].a_re, static_cast<float>(-32767 * kSplitAmpLsb));
  EXPECT_FLOAT_EQ(q.ph[0].kp_v_s, kp_v);
  EXPECT_FLOAT_EQ(q.ph[1].kp_v_s, 0.0f);
  EXPECT_FLOAT_EQ(q.omega_rad_s, static_cast<float>(65535 * kSplitOmegaLsb));
}

TEST(SplitWire, TheFeedbackIsQuantisedToItsLsbsAndTheSampleCountersAreWidened) {
  SplitFeedbackMsg m;
  m.sample = (std::uint64_t{1} << 32) + 70000;
  m.v_pcc[1][0] = 12.3456;
  m.i_inv[2][1] = -1.2345;
  m.v_grid[0][1] = 400.0;
  m.v_dc_v = 199.996;
  m.status = 0x2003;
  const SplitFeedbackMsg q = QuantizeSplitFeedback(m, (std::uint64_t{1} << 32) + 69965);
  EXPECT_EQ(q.sample, m.sample);  // 32 bits on the wire, widened against the host's last k
  EXPECT_DOUBLE_EQ(q.v_pcc[1][0], 1235 * kSplitVoltLsb);
  EXPECT_DOUBLE_EQ(q.i_inv[2][1], -617 * kSplitAmpLsb);  // -617.25 LSB
  EXPECT_DOUBLE_EQ(q.v_grid[0][1], 32767 * kSplitVoltLsb);
  EXPECT_DOUBLE_EQ(q.v_dc_v, 20000 * kSplitVdcLsb);
  EXPECT_EQ(q.status, 0x2003);
  // n0's low 16 bits across a wrap of the board's counter: the n0 nearest to the board's sample.
  SplitReferenceMsg r;
  r.valid_from = 0x30005;
  EXPECT_EQ(QuantizeSplitReference(r, 0.35f, 0x2FFF0).valid_from, 0x30005u);
  EXPECT_EQ(QuantizeSplitReference(r, 0.35f, 0x30010).valid_from, 0x30005u);
}

}  // namespace
}  // namespace svoc::board
