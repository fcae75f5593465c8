// The board's split mode in one object (io_drivers/board/core/split_board.hpp) against a host made of
// the same codec: the measurement frames at every exchange sample carry the QSGs' phasors, a reference
// takes over at its n0 and the legs are SplitLoop's, a stale reference turns the gates off at once
// and trips N_miss samples later (re-armed by a GATE_ENABLE 0 -> 1 edge), an overcurrent trips in its
// sample and is reported, a corrupted reference is rejected and flagged in STATUS; no heap.
#include <gtest/gtest.h>

#include <cmath>

#include "io_drivers/board/core/split_board.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::board::core {
namespace {

constexpr float kW = 314.15927f;
constexpr double kTs = 50e-6;

struct Adc {  // a balanced 50 Hz set: 70.7 V peak at the PCC and the grid, 8 A
  float i[3], v[3], vdc = 200.0f;
  void At(uint64_t n) {
    for (int x = 0; x < 3; ++x) {
      const double th = kW * kTs * static_cast<double>(n) - 2.0943951023931953 * x;
      v[x] = static_cast<float>(70.7 * std::cos(th));
      i[x] = static_cast<float>(8.0 * std::sin(th));
    }
  }
};

SplitBoardConfig Cfg(SplitVariant v = SplitVariant::kFd) {
  SplitBoardConfig c;
  c.divider = 8;
  c.variant = v;
  return c;
}

SplitReference Ref(uint64_t n0, bool gate) {
  SplitReference r;
  r.valid_from = n0;
  r.omega_rad_s = kW;
  for (int x = 0; x < 3; ++x) {
    const float th = kW * static_cast<float>(kTs) * static_cast<float>(n0) - 2.0943951f * static_cast<float>(x);
    r.ph[x] = {70.7f * std::cos(th), 70.7f * std::sin(th), 0.5f, 0.1f, 0.25f};
  }
  r.gate_enable = gate;
  return r;
}

// Sends a reference to the board in its variant.
void Send(SplitBoard& b, SplitEncoder& host, const SplitReference& r) {
  SplitFrame f[kSplitRefFrames];
  const int n = host.EncodeReference(r, b.config().kp_v, b.config().variant, f);
  for (int j = 0; j < n; ++j) b.OnFrame(f[j]);
}

TEST(SplitBoard, EveryExchangeSampleSendsTheQsgPhasorsAndTheHostDecodesThemWithinHalfAnLsb) {
  for (SplitVariant v : {SplitVariant::kClassic, SplitVariant::kFd}) {
    SplitBoard b(Cfg(v));
    b.Background();  // tunes the QSGs to omega0
    SplitDecoder host;
    Adc adc;
    int got = 0;
    for (uint64_t n = 0; n < 400; ++n) {
      adc.At(n);
      const SplitBoardTx& tx = b.BeginSample(n, adc.i, adc.v, adc.v, adc.vdc);
      ASSERT_EQ(tx.n_frames, n % 8 == 0 ? (v == SplitVariant::kFd ? 1 : kSplitMeasFrames) : 0) << n;
      SplitRx r = SplitRx::kIgnored;
      for (int j = 0; j < tx.n_frames; ++j) r = host.OnFrame(tx.frames[j]);
      if (tx.n_frames > 0) {
        ASSERT_EQ(r, SplitRx::kMeasurement);
        ++got;
        const SplitMeasurement& m = host.measurement();
        EXPECT_EQ(m.k, n);
        EXPECT_EQ(m.status, b.core().status());
        EXPECT_NEAR(m.v_dc_v, 200.0f, 0.005f);
        for (int x = 0; x < 3; ++x) {
          EXPECT_NEAR(m.i_inv[x].re, b.qsg().phasor(x).re, 0.001 + 1e-6);
          EXPECT_NEAR(m.v_pcc[x].im, b.qsg().phasor(3 + x).im, 0.005 + 1e-5);
          EXPECT_NEAR(m.v_grid[x].re, b.qsg().phasor(6 + x).re, 0.005 + 1e-5);
        }
      }
      b.EndSample();
    }
    EXPECT_EQ(got, 50);
    // After the QSGs settle (~ 5 / (k omega / 2) = 26 ms) the phasor's magnitude is the signal's peak.
    const Phasor p = host.measurement().v_pcc[0];
    EXPECT_NEAR(std::hypot(p.re, p.im), 70.7, 0.7);  // 1 %: the settling left after 20 ms at k = 1.2
  }
}

TEST(SplitBoard, AReferenceTakesOverAtItsN0AndTheLegsAreTheSplitLoops) {
  SplitBoard b(Cfg());
  b.Background();
  SplitEncoder host;
  Adc adc;
  for (uint64_t n = 0; n < 60; ++n) {
    adc.At(n);
    b.BeginSample(n, adc.i, adc.v, adc.v, adc.vdc);
    if (n == 5) {
      b.OnControllerHeartbeat();
      Send(b, host, Ref(20, true));  // the host answers measurement 0 with a reference valid from 20
    }
    const SplitBoardOutput& o = b.EndSample();
    EXPECT_EQ(o.gates_enabled, n >= 20) << n;
    for (int x = 0; x < 3; ++x) EXPECT_EQ(o.u_leg_v[x], n >= 20 ? b.split().output().u_leg_v[x] : 0.0f);
  }
  EXPECT_EQ(b.decoder().counters().references, 1u);
  EXPECT_FALSE(b.core().latched());
}

TEST(SplitBoard, AStaleReferenceTurnsTheGatesOffAtOnceTripsNMissSamplesLaterAndAnEnableEdgeRearms) {
  SplitBoardConfig cfg = Cfg();
  cfg.split.max_hold_samples = 24;  // three exchanges
  SplitBoard b(cfg);
  b.Background();
  SplitEncoder host;
  Adc adc;
  uint64_t gates_off_at = 0, trip_at = 0;
  for (uint64_t n = 0; n < 120; ++n) {
    adc.At(n);
    b.BeginSample(n, adc.i, adc.v, adc.v, adc.vdc);
    if (n % 8 == 0) b.OnControllerHeartbeat();
    if (n == 2) Send(b, host, Ref(10, true));  // the last reference for a while: stale after 10 + 24
    if (n == 80) Send(b, host, Ref(88, false));  // the operator's reset: enable 0 ...
    if (n == 96) Send(b, host, Ref(104, true));  // ... then 1
    const SplitBoardOutput& o = b.EndSample();
    if (n > 10 && !o.gates_enabled && gates_off_at == 0) gates_off_at = n;
    if (b.core().latched() && trip_at == 0) trip_at = n;
    if (n >= 104) {
      EXPECT_TRUE(o.gates_enabled) << n;
    }
  }
  EXPECT_EQ(gates_off_at, 35u);  // sample - n0 > 24
  EXPECT_EQ(trip_at, 37u);       // N_miss = 3 samples without a fresh reference: 35, 36, 37
  EXPECT_EQ(b.core().counters().trips, 1u);
  EXPECT_FALSE(b.core().latched());  // re-armed by the 0 -> 1 edge
}

TEST(SplitBoard, AnOvercurrentTripsTheGatesInItsSampleAndIsReportedWithThatSample) {
  SplitBoard b(Cfg());
  b.Background();
  SplitEncoder host;
  Adc adc;
  for (uint64_t n = 0; n < 60; ++n) {
    adc.At(n);
    if (n == 40) adc.i[1] = 35.0f;  // > I_trip = 30 A
    const SplitBoardTx& tx = b.BeginSample(n, adc.i, adc.v, adc.v, adc.vdc);
    if (n == 40) {
      ASSERT_TRUE(tx.fault);
      EXPECT_EQ(tx.fault_report.code, Fault::kOvercurrent);
      EXPECT_EQ(tx.fault_report.sample, 40u);
    }
    if (n % 8 == 0) b.OnControllerHeartbeat();
    if (n == 1) Send(b, host, Ref(8, true));
    if (n % 8 == 1 && n > 1) Send(b, host, Ref(n + 7, true));
    const SplitBoardOutput& o = b.EndSample();
    EXPECT_EQ(o.gates_enabled, n >= 8 && n < 40) << n;
  }
  EXPECT_TRUE(b.core().latched());
  EXPECT_TRUE(b.core().status() & status::kTripOcB);
}

TEST(SplitBoard, ACorruptedReferenceIsRejectedNotAppliedAndFlaggedInStatus) {
  SplitBoard b(Cfg(SplitVariant::kClassic));
  b.Background();
  SplitEncoder host;
  Adc adc;
  SplitFrame f[kSplitRefFrames];
  for (uint64_t n = 0; n < 30; ++n) {
    adc.At(n);
    b.BeginSample(n, adc.i, adc.v, adc.v, adc.vdc);
    const uint16_t st = b.core().status();  // sent with measurement n
    if (n == 4) {
      const int k = host.EncodeReference(Ref(10, true), 0.25f, SplitVariant::kClassic, f);
      f[2].data[5] ^= 0x08;
      for (int j = 0; j < k; ++j) b.OnFrame(f[j]);
    }
    if (n == 5) {
      EXPECT_TRUE(st & status::kCmdRejected);
    }
    EXPECT_FALSE(b.EndSample().gates_enabled);
  }
  EXPECT_EQ(b.decoder().counters().crc, 1u);
  EXPECT_EQ(b.core().counters().frames_rejected, 1u);
  EXPECT_FALSE(b.split().active());
}

TEST(SplitBoard, ASampleWithAnExchangeDoesNotAllocate) {
  SplitBoard b(Cfg(SplitVariant::kClassic));
  b.Background();
  SplitEncoder host;
  SplitFrame f[kSplitRefFrames];
  Adc adc;
  svoc::test::MallocGuard guard;
  for (uint64_t n = 0; n < 200; ++n) {
    adc.At(n);
    b.BeginSample(n, adc.i, adc.v, adc.v, adc.vdc);
    if (n % 8 == 1) {
      const int k = host.EncodeReference(Ref(n + 7, true), 0.25f, SplitVariant::kClassic, f);
      for (int j = 0; j < k; ++j) b.OnFrame(f[j]);
    }
    b.EndSample();
    b.Background();
  }
  EXPECT_EQ(guard.Count(), 0u);
  EXPECT_EQ(b.decoder().counters().references, 25u);
}

}  // namespace
}  // namespace svoc::board::core
