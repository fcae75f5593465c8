// Bus budget against hand-computed frame lengths (Linux include/linux/can/length.h, SFF).
#include <gtest/gtest.h>

#include <string>

#include "io_drivers/board/bus_budget.hpp"

namespace svoc::board {
namespace {

// Hand computation: stuff(n) = n + (n - 1) / 4.
//  classic len 8: 19 + 64 + 16 = 99 -> 99 + 24 = 123, + 9 + 3 = 135; unstuffed 99 + 12 = 111.
//  classic len 0: 35 -> 35 + 8 = 43, + 12 = 55; unstuffed 47.
//  FD len 64: 22 + 512 = 534 -> 534 + 133 = 667, + 33 + 12 = 712; unstuffed 534 + 45 = 579.
//  FD len 12: 22 + 96 = 118 -> 118 + 29 = 147, + 28 + 12 = 187; unstuffed 118 + 40 = 158.
//  FD len 32: 22 + 256 = 278 -> 278 + 69 = 347, + 33 + 12 = 392; unstuffed 278 + 45 = 323.
TEST(BusBudget, FrameLengthsMatchLinuxLengthH) {
  EXPECT_EQ(CanClassicFrameBits(8, false), 111);
  EXPECT_EQ(CanClassicFrameBits(8, true), 135);
  EXPECT_EQ(CanClassicFrameBits(0, false), 47);
  EXPECT_EQ(CanClassicFrameBits(0, true), 55);
  EXPECT_EQ(CanFdFrameBits(64, false), 579);
  EXPECT_EQ(CanFdFrameBits(64, true), 712);
  EXPECT_EQ(CanFdFrameBits(12, false), 158);
  EXPECT_EQ(CanFdFrameBits(12, true), 187);
  EXPECT_EQ(CanFdFrameBits(32, false), 323);
  EXPECT_EQ(CanFdFrameBits(32, true), 392);
  EXPECT_EQ(CanFdFrameBits(16, true), 22 + 128 + (150 - 1) / 4 + 28 + 12);  // still CRC-17
  EXPECT_EQ(CanFdFrameBits(20, true), 22 + 160 + (182 - 1) / 4 + 33 + 12);  // CRC-21
  EXPECT_EQ(CanFdNominalBits(true), 21 + 12);
  EXPECT_EQ(CanFdRoundLen(9), 12);
  EXPECT_EQ(CanFdRoundLen(33), 48);
  EXPECT_EQ(CanFdRoundLen(65), -1);
}

TEST(BusBudget, ClassicAtSeveralBitRates) {
  for (double bps : {125e3, 250e3, 500e3, 1e6}) {
    BusConfig cfg{LinkKind::kClassic, bps, 0.0, 0.8, 10};
    // 5 frames per exchange x 135 bits; heartbeats 2 x 135 bits x 100 Hz.
    const double ex = 5 * 135 / bps;
    const double per = 2 * 135 * 100 / bps;
    const BudgetReport r = ComputeBudget(cfg, 100.0);
    EXPECT_NEAR(r.exchange_time_s, ex, 1e-12) << bps;
    EXPECT_NEAR(r.periodic_load, per, 1e-12) << bps;
    EXPECT_NEAR(r.load, ex * 100 + per, 1e-12) << bps;
    EXPECT_NEAR(r.max_rate_hz, (0.8 - per) / ex, 1e-6) << bps;
  }
  // 1 Mbit/s: 675 us per exchange, 20 kHz refused, the message names the rate that fits.
  BusConfig cfg{LinkKind::kClassic, 1e6, 0.0, 0.8, 10};
  BudgetReport r = ComputeBudget(cfg, 20000.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NEAR(r.max_rate_hz, (0.8 - 0.027) / 675e-6, 1e-6);  // 1145.2 Hz
  EXPECT_EQ(r.min_divider_20k, 18);                          // 1111 Hz
  EXPECT_NE(r.message.find("1145 Hz"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("20 kHz / 18"), std::string::npos) << r.message;
  EXPECT_TRUE(ComputeBudget(cfg, 1111.0).ok);
  EXPECT_FALSE(ComputeBudget(cfg, 1200.0).ok);
  // A configurable maximum load.
  cfg.max_load = 0.5;
  EXPECT_FALSE(ComputeBudget(cfg, 1000.0).ok);
}

TEST(BusBudget, FdAtSeveralBitRates) {
  struct Case {
    double nom, data;
  };
  for (Case c : {Case{500e3, 2e6}, Case{1e6, 5e6}, Case{1e6, 8e6}, Case{2e6, 8e6}}) {
    BusConfig cfg{LinkKind::kFd, c.nom, c.data, 0.8, 10};
    // MEAS_FD 32 B: 392 bits, 33 nominal; CMD 12 B: 187 bits, 33 nominal; heartbeats classic.
    const double ex = (33 / c.nom + 359 / c.data) + (33 / c.nom + 154 / c.data);
    const double per = 2 * 135 * 100 / c.nom;
    const BudgetReport r = ComputeBudget(cfg, 1000.0);
    EXPECT_NEAR(r.exchange_time_s, ex, 1e-12);
    EXPECT_NEAR(r.load, ex * 1000 + per, 1e-12);
    EXPECT_NEAR(r.max_rate_hz, (0.8 - per) / ex, 1e-6);
  }
  BusConfig cfg{LinkKind::kFd, 1e6, 5e6, 0.8, 10};
  const BudgetReport r = ComputeBudget(cfg, 20000.0);
  EXPECT_NEAR(r.exchange_time_s, 168.6e-6, 1e-9);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.min_divider_20k, 5);
  EXPECT_TRUE(ComputeBudget(cfg, 4000.0).ok);
  // No bit-rate switch: the whole frame at the nominal rate.
  const BusFrame nobrs{64, true, false, 1.0, 0.0, 0};
  EXPECT_NEAR(FrameTimeS(cfg, nobrs), 712e-6, 1e-12);
  const BusFrame brs{64, true, true, 1.0, 0.0, 0};
  EXPECT_NEAR(FrameTimeS(cfg, brs), 33e-6 + (712 - 33) / 5e6, 1e-12);
}

TEST(BusBudget, SerialPerDirectionAndVcan) {
  BusConfig cfg{LinkKind::kSerial, 5e6, 0.0, 0.95, 10};
  BudgetReport r = ComputeBudget(cfg, 20000.0);
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.exchange_time_s, 23 * 10 / 5e6, 1e-12);  // the measurement direction
  EXPECT_NEAR(r.load, 46e-6 * 20000 + 12 * 10 * 100 / 5e6, 1e-12);
  cfg.nominal_bps = 921600;
  r = ComputeBudget(cfg, 20000.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("highest exchange rate"), std::string::npos);
  BusConfig vc{LinkKind::kVcan, 0, 0, 0.8, 10};
  EXPECT_TRUE(ComputeBudget(vc, 20000.0).ok);
}

}  // namespace
}  // namespace svoc::board
