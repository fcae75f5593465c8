// Decoding of SocketCAN error frames (include/uapi/linux/can/error.h). Pure: works on the id and the
// 8 data bytes of an error frame, so it is testable without a CAN interface.
#pragma once

#include <cstdint>

namespace svoc::io {

struct CanErrorInfo {
  bool bus_off = false;
  bool error_passive = false;   // rx or tx error counter >= 128
  bool error_warning = false;   // rx or tx error counter >= 96
  bool back_to_active = false;  // the controller is error-active again
  bool restarted = false;       // the controller was restarted (after bus-off)
  bool rx_overflow = false;     // controller rx buffer overflow
  bool tx_timeout = false;
  bool lost_arbitration = false;
  bool protocol_violation = false;
  bool transceiver = false;
  bool no_ack = false;
  bool bus_error = false;
  bool has_counters = false;    // CAN_ERR_CNT: data[6] tx, data[7] rx error counters
  std::uint8_t tx_errors = 0, rx_errors = 0;
};

// Error-frame bits in can_id (CAN_ERR_FLAG set) and the controller-status byte data[1].
namespace canerr {
inline constexpr std::uint32_t kFlag = 0x20000000U;  // CAN_ERR_FLAG
inline constexpr std::uint32_t kTxTimeout = 0x001, kLostArb = 0x002, kCrtl = 0x004, kProt = 0x008,
                               kTrx = 0x010, kAck = 0x020, kBusOff = 0x040, kBusError = 0x080,
                               kRestarted = 0x100, kCnt = 0x200;
inline constexpr std::uint8_t kCrtlRxOverflow = 0x01, kCrtlTxOverflow = 0x02, kCrtlRxWarning = 0x04,
                              kCrtlTxWarning = 0x08, kCrtlRxPassive = 0x10, kCrtlTxPassive = 0x20,
                              kCrtlActive = 0x40;
}  // namespace canerr

constexpr CanErrorInfo DecodeCanError(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t len) noexcept {
  CanErrorInfo e;
  const std::uint8_t crtl = len > 1 ? data[1] : 0;
  e.bus_off = can_id & canerr::kBusOff;
  e.restarted = can_id & canerr::kRestarted;
  e.tx_timeout = can_id & canerr::kTxTimeout;
  e.lost_arbitration = can_id & canerr::kLostArb;
  e.protocol_violation = can_id & canerr::kProt;
  e.transceiver = can_id & canerr::kTrx;
  e.no_ack = can_id & canerr::kAck;
  e.bus_error = can_id & canerr::kBusError;
  if (can_id & canerr::kCrtl) {
    e.error_passive = crtl & (canerr::kCrtlRxPassive | canerr::kCrtlTxPassive);
    e.error_warning = crtl & (canerr::kCrtlRxWarning | canerr::kCrtlTxWarning);
    e.rx_overflow = crtl & (canerr::kCrtlRxOverflow | canerr::kCrtlTxOverflow);
    e.back_to_active = crtl & canerr::kCrtlActive;
  }
  if ((can_id & canerr::kCnt) && len >= 8) {
    e.has_counters = true;
    e.tx_errors = data[6];
    e.rx_errors = data[7];
  }
  return e;
}

}  // namespace svoc::io
