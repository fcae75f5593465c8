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

TEST(SplitBudget, ClassicOneMegabitExchangesAt20kHzOver39WithADelayOf41Samples) {
  const SplitExchange e = ChooseSplitExchange(Classic(1e6), SplitFrames(LinkKind::kClassic));
  ASSERT_TRUE(e.ok) << e.reason;
  // An 8-byte classic frame is 135 bits worst case (stuffed, with intermission): 135 us at 1 Mbit/s.
  // Protocol v2's 6 + 5 frames per exchange = 1485 us, heartbeats 2 x 100 Hz x 135 us = 2.7 % load:
  // the rate at 80 % is (0.8 - 0.027) / 1485 us = 520.5 Hz, so 20 kHz / 39 = 512.8 Hz.
  EXPECT_EQ(e.divider, 39);
  EXPECT_NEAR(e.rate_hz, 20000.0 / 39.0, 1e-9);
  EXPECT_LE(e.load, 0.8);
  EXPECT_GT(ComputeBudget(Classic(1e6), 20000.0 / 38.0, SplitFrames(LinkKind::kClassic)).load, 0.8);
  // Latency = 135 (frame in progress) + 6 x 135 + 250 (host) + 135 + 5 x 135 = 2005 us; D = 41.
  EXPECT_NEAR(e.latency_s, 2005e-6, 1e-9);
  EXPECT_EQ(e.delay_samples, 41);
}

TEST(SplitBudget, FdOneFiveExchangesAt20kHzOver8AndHalfAMegabitClassicOver80) {
  const SplitExchange fd = ChooseSplitExchange(Fd(1e6, 5e6), SplitFrames(LinkKind::kFd));
  ASSERT_TRUE(fd.ok) << fd.reason;
  EXPECT_EQ(fd.divider, 8);
  EXPECT_EQ(fd.delay_samples, static_cast<int>(std::ceil(fd.latency_s / 50e-6 - 1e-9)));
  EXPECT_EQ(fd.delay_samples, 16);
  // The latency is the longest frame twice, both directions' frames and the host's 250 us.
  double up = 0, down = 0, longest = 0;
  for (const BusFrame& f : SplitFrames(LinkKind::kFd)) {
    longest = std::max(longest, FrameTimeS(Fd(1e6, 5e6), f));
    (f.direction == 0 ? up : down) += FrameTimeS(Fd(1e6, 5e6), f) * f.per_exchange;
  }
  EXPECT_NEAR(fd.latency_s, 2 * longest + up + down + 250e-6, 1e-12);
  const SplitExchange c500 = ChooseSplitExchange(Classic(500e3), SplitFrames(LinkKind::kClassic));
  ASSERT_TRUE(c500.ok);
  EXPECT_EQ(c500.divider, 80);
  EXPECT_EQ(c500.delay_samples, 76);  // 3760 us
  const SplitExchange fd28 = ChooseSplitExchange(Fd(2e6, 8e6), SplitFrames(LinkKind::kFd));
  ASSERT_TRUE(fd28.ok);
  EXPECT_EQ(fd28.divider, 5);
}

TEST(SplitBudget, RefusesVcanAndABusWhoseHeartbeatsAloneExceedTheLoad) {
  BusConfig v;
  v.kind = LinkKind::kVcan;
  const SplitExchange e = ChooseSplitExchange(v, SplitFrames(LinkKind::kClassic));
  EXPECT_FALSE(e.ok);
  EXPECT_NE(e.reason.find("vcan"), std::string::npos) << e.reason;
  std::vector<BusFrame> frames = SplitFrames(LinkKind::kClassic);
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

// The wire's scalings (core/split_frames.hpp split_scale).
constexpr double kVoltLsb = 0.01, kAmpLsb = 0.002, kOmegaLsb = 0.01;

TEST(SplitWire, TheReferencesQuantisationErrorIsWithinHalfAnLsbAndSaturatesSymmetrically) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> v(-320.0, 320.0), a(-60.0, 60.0), s(0.0, 1.0), w(0.0, 600.0);
  const float kp_v = 0.35f;
  for (core::SplitVariant var : {core::SplitVariant::kClassic, core::SplitVariant::kFd}) {
    for (int n = 0; n < 10000; ++n) {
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
      const core::SplitReference q = QuantizeSplitReference(m, kp_v, var, m.valid_from - 40);
      EXPECT_EQ(q.valid_from, m.valid_from);
      // Half an LSB, plus float32's roundings of the value, of value x 100 and of the decoded raw x LSB
      // (each <= 2^-24 relative: < 4e-5 V at 320 V, < 8e-6 A at 60 A).
      EXPECT_LE(std::abs(q.omega_rad_s - m.omega_rad_s), 0.5 * kOmegaLsb + 1e-4);
      for (int x = 0; x < 3; ++x) {
        EXPECT_LE(std::abs(q.ph[x].v_re - m.v_re[x]), 0.5 * kVoltLsb + 4e-5);
        EXPECT_LE(std::abs(q.ph[x].v_im - m.v_im[x]), 0.5 * kVoltLsb + 4e-5);
        EXPECT_LE(std::abs(q.ph[x].a_re - m.a_re[x]), 0.5 * kAmpLsb + 8e-6);
        EXPECT_LE(std::abs(q.ph[x].a_im - m.a_im[x]), 0.5 * kAmpLsb + 8e-6);
        EXPECT_LE(std::abs(q.ph[x].kp_v_s - kp_v * m.scale[x]), kp_v * 0.5 / 255.0 + 1e-6);
      }
    }
  }
  SplitReferenceMsg big;
  big.v_re[0] = 1e6;
  big.v_re[1] = -1e6;
  big.a_re[0] = -1e6;
  big.scale[0] = 2.0;
  big.scale[1] = -1.0;
  big.omega_rad_s = 1e6;
  const core::SplitReference q = QuantizeSplitReference(big, kp_v, core::SplitVariant::kFd, 0);
  EXPECT_FLOAT_EQ(q.ph[0].v_re, static_cast<float>(32767 * kVoltLsb));
  EXPECT_FLOAT_EQ(q.ph[1].v_re, static_cast<float>(-32767 * kVoltLsb));  // -32768 never used
  EXPECT_FLOAT_EQ(q.ph[0].a_re, static_cast<float>(-32767 * kAmpLsb));
  EXPECT_FLOAT_EQ(q.ph[0].kp_v_s, kp_v);
  EXPECT_FLOAT_EQ(q.ph[1].kp_v_s, 0.0f);
  EXPECT_FLOAT_EQ(q.omega_rad_s, static_cast<float>(65535 * kOmegaLsb));
}

TEST(SplitWire, TheFeedbackIsQuantisedToItsLsbsAndTheSampleCountersAreWidened) {
  core::SplitMeasurement m;
  const std::uint64_t k = (std::uint64_t{1} << 32) + 70000;
  m.k = static_cast<std::uint32_t>(k);
  m.v_pcc[1].re = 12.3456f;
  m.i_inv[2].im = -1.2345f;
  m.v_grid[0].im = 400.0f;
  m.v_dc_v = 199.996f;
  m.status = 0x2003;
  for (core::SplitVariant var : {core::SplitVariant::kClassic, core::SplitVariant::kFd}) {
    const SplitFeedbackMsg q = QuantizeSplitFeedback(m, var, (std::uint64_t{1} << 32) + 69965);
    EXPECT_EQ(q.sample, k);  // 32 bits on the wire, widened against the host's last k
    EXPECT_FLOAT_EQ(static_cast<float>(q.v_pcc[1][0]), 1235 * 0.01f);
    EXPECT_FLOAT_EQ(static_cast<float>(q.i_inv[2][1]), -617 * 0.002f);  // -617.25 LSB
    EXPECT_FLOAT_EQ(static_cast<float>(q.v_grid[0][1]), 32767 * 0.01f);  // saturated
    EXPECT_FLOAT_EQ(static_cast<float>(q.v_dc_v), 20000 * 0.01f);
    EXPECT_EQ(q.status, 0x2003);
  }
  // n0's low 16 bits across a wrap of the board's counter: the n0 nearest to the board's sample.
  SplitReferenceMsg r;
  r.valid_from = 0x30005;
  EXPECT_EQ(QuantizeSplitReference(r, 0.35f, core::SplitVariant::kClassic, 0x2FFF0).valid_from, 0x30005u);
  EXPECT_EQ(QuantizeSplitReference(r, 0.35f, core::SplitVariant::kFd, 0x30010).valid_from, 0x30005u);
}

}  // namespace
}  // namespace svoc::board
