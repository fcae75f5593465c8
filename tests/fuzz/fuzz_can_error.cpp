// Fuzzes the SocketCAN error-frame decoder (io_drivers/can/can_errors.hpp, DecodeCanError).
// Input: [can_id: 4 bytes LE][len: 1 byte][data...]; data is copied to a heap buffer of exactly
// min(len, bytes left) bytes, and len is passed as given but never larger than that buffer (the caller
// contract: can_socket.cpp passes the frame's own len with its 8-byte data), so ASan sees any read
// past what the length allows.
// Invariants: each flag is exactly its bit of can_id (controller-status flags only with CAN_ERR_CRTL
// and data[1] present); the error counters only with CAN_ERR_CNT and len >= 8, and then equal to
// data[6], data[7]; the decoder is a pure function (same input, same output).
#include <vector>

#include "io_drivers/can/can_errors.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  svoc::fuzz::Reader in(data, size);
  const std::uint32_t can_id = in.U32();
  std::uint8_t len = in.U8();
  std::vector<std::uint8_t> buf;
  const std::string rest = in.Rest();
  buf.assign(rest.begin(), rest.end());
  if (buf.size() > 64) buf.resize(64);  // struct canfd_frame holds 64 bytes
  if (len > buf.size()) len = static_cast<std::uint8_t>(buf.size());
  buf.resize(len);  // exact size: nothing past len is readable
  const std::uint8_t* d = buf.empty() ? nullptr : buf.data();
  const CanErrorInfo e = DecodeCanError(can_id, d, len);

  namespace ce = canerr;
  FUZZ_CHECK(e.bus_off == ((can_id & ce::kBusOff) != 0), "bus_off");
  FUZZ_CHECK(e.restarted == ((can_id & ce::kRestarted) != 0), "restarted");
  FUZZ_CHECK(e.tx_timeout == ((can_id & ce::kTxTimeout) != 0), "tx_timeout");
  FUZZ_CHECK(e.lost_arbitration == ((can_id & ce::kLostArb) != 0), "lost_arbitration");
  FUZZ_CHECK(e.protocol_violation == ((can_id & ce::kProt) != 0), "protocol_violation");
  FUZZ_CHECK(e.transceiver == ((can_id & ce::kTrx) != 0), "transceiver");
  FUZZ_CHECK(e.no_ack == ((can_id & ce::kAck) != 0), "no_ack");
  FUZZ_CHECK(e.bus_error == ((can_id & ce::kBusError) != 0), "bus_error");
  const bool crtl = (can_id & ce::kCrtl) && len > 1;
  const std::uint8_t c = crtl ? d[1] : 0;
  FUZZ_CHECK(e.error_passive == ((c & (ce::kCrtlRxPassive | ce::kCrtlTxPassive)) != 0), "error_passive");
  FUZZ_CHECK(e.error_warning == ((c & (ce::kCrtlRxWarning | ce::kCrtlTxWarning)) != 0), "error_warning");
  FUZZ_CHECK(e.rx_overflow == ((c & (ce::kCrtlRxOverflow | ce::kCrtlTxOverflow)) != 0), "rx_overflow");
  FUZZ_CHECK(e.back_to_active == ((c & ce::kCrtlActive) != 0), "back_to_active");
  const bool cnt = (can_id & ce::kCnt) && len >= 8;
  FUZZ_CHECK(e.has_counters == cnt, "has_counters with len %d", len);
  FUZZ_CHECK(cnt ? (e.tx_errors == d[6] && e.rx_errors == d[7]) : (e.tx_errors == 0 && e.rx_errors == 0),
             "error counters");
  const CanErrorInfo again = DecodeCanError(can_id, d, len);
  FUZZ_CHECK(std::memcmp(&again, &e, sizeof e) == 0, "not deterministic");
  return 0;
}
