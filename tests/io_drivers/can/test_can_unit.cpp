// SocketCAN front-end pieces that run without a CAN interface.
#include <gtest/gtest.h>

#include <array>

#include "io_drivers/can/can_errors.hpp"
#include "io_drivers/can/can_frontend.hpp"

namespace svoc::io {
namespace {

TEST(CanErrors, DecodesBusOffErrorPassiveRestartedAndCounters) {
  std::array<std::uint8_t, 8> d{};
  CanErrorInfo e = DecodeCanError(canerr::kFlag | canerr::kBusOff, d.data(), 8);
  EXPECT_TRUE(e.bus_off);
  EXPECT_FALSE(e.error_passive);
  d[1] = canerr::kCrtlTxPassive;
  d[6] = 130;
  d[7] = 5;
  e = DecodeCanError(canerr::kFlag | canerr::kCrtl | canerr::kCnt, d.data(), 8);
  EXPECT_TRUE(e.error_passive);
  EXPECT_TRUE(e.has_counters);
  EXPECT_EQ(e.tx_errors, 130);
  EXPECT_EQ(e.rx_errors, 5);
  d[1] = canerr::kCrtlRxWarning;
  e = DecodeCanError(canerr::kFlag | canerr::kCrtl, d.data(), 8);
  EXPECT_TRUE(e.error_warning);
  EXPECT_FALSE(e.error_passive);
  EXPECT_FALSE(e.has_counters);
  e = DecodeCanError(canerr::kFlag | canerr::kRestarted, d.data(), 8);
  EXPECT_TRUE(e.restarted);
  d[1] = canerr::kCrtlActive;
  e = DecodeCanError(canerr::kFlag | canerr::kCrtl | canerr::kAck | canerr::kProt, d.data(), 8);
  EXPECT_TRUE(e.back_to_active);
  EXPECT_TRUE(e.no_ack);
  EXPECT_TRUE(e.protocol_violation);
}

TEST(CanFrontEnd, RefusesAConfigurationOverTheBusBudget) {
  CanFrontEndConfig cfg;
  cfg.variant = board::Variant::kClassic;
  cfg.bus = board::BusConfig{board::LinkKind::kClassic, 1e6, 0.0, 0.8, 10};
  cfg.exchange_rate_hz = 20000.0;
  CanFrontEnd fe(cfg);
  std::string err;
  EXPECT_FALSE(fe.Open(&err));
  EXPECT_NE(err.find("highest exchange rate that fits is 1145 Hz"), std::string::npos) << err;
  // FD variant on an FD bus at 1/5 Mbit/s: 4 kHz fits, 5 kHz does not.
  cfg.variant = board::Variant::kFd;
  cfg.bus = board::BusConfig{board::LinkKind::kFd, 1e6, 5e6, 0.8, 10};
  cfg.exchange_rate_hz = 5000.0;
  CanFrontEnd fe2(cfg);
  EXPECT_FALSE(fe2.Open(&err));
  EXPECT_NE(err.find("4585 Hz"), std::string::npos) << err;
  // Mismatched bus kind and variant.
  cfg.variant = board::Variant::kClassic;
  cfg.exchange_rate_hz = 100.0;
  CanFrontEnd fe3(cfg);
  EXPECT_FALSE(fe3.Open(&err));
  EXPECT_NE(err.find("does not match"), std::string::npos) << err;
}

TEST(CanFrontEnd, FiltersCoverExactlyTheBoardIds) {
  const auto filters = CanFrontEnd::BoardFilters();
  auto passes = [&](std::uint32_t id) {
    for (const auto& f : filters) {
      if ((id & f.mask) == (f.id & f.mask)) return true;
    }
    return false;
  };
  for (std::uint32_t id : {board::id::kBoardFault, board::id::kBoardHeartbeat, board::id::kMeasCurrent,
                           board::id::kMeasVpcc, board::id::kMeasVgrid, board::id::kMeasStatus, board::id::kMeasFd}) {
    EXPECT_TRUE(passes(id)) << std::hex << id;
  }
  for (std::uint32_t id : {board::id::kCtrlHeartbeat, board::id::kCmdVref, board::id::kCmdMod, board::id::kCmdVrefFd,
                           board::id::kCmdModFd, 0x114u, 0x555u, 0x80000110u /* EFF */}) {
    EXPECT_FALSE(passes(id)) << std::hex << id;
  }
}

}  // namespace
}  // namespace svoc::io
