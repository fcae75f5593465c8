#include "plant_hil/board_emulator/serial_board_link.hpp"

#include "rt_app/runtime/monotonic.hpp"

#include <array>

namespace svoc::board {

bool SerialBoardLink::Open(std::string* error) {
  return cfg_.adopt_fd >= 0 ? port_.Adopt(cfg_.adopt_fd, cfg_.baud, error) : port_.Open(cfg_.device, cfg_.baud, error);
}

void SerialBoardLink::Write(const std::uint8_t* p, std::size_t n) noexcept {
  // A board UART: wait for room (bounded) rather than drop; a frame is small.
  const std::int64_t deadline = rt::MonotonicNs() + 100000000;
  while (n > 0) {
    const long w = port_.Write(p, n);
    if (w < 0) {
      ++tx_short_;
      return;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    if (n > 0 && rt::MonotonicNs() > deadline) {
      ++tx_short_;
      return;
    }
  }
}

void SerialBoardLink::Send(const BoardTx& tx) noexcept {
  std::array<std::uint8_t, kSerialMaxWireBytes> w;
  Write(w.data(), enc_.EncodeMeasurement(tx.meas, w.data()));
  if (tx.heartbeat) Write(w.data(), enc_.EncodeHeartbeat(tx.hb, true, w.data()));
  if (tx.fault) Write(w.data(), enc_.EncodeFault(tx.fault_report, w.data()));
}

void SerialBoardLink::Poll(BoardSession& session) noexcept {
  std::array<std::uint8_t, 256> buf;
  Decoded d;
  for (;;) {
    const long n = port_.Read(buf.data(), buf.size());
    if (n <= 0) return;
    for (long i = 0; i < n; ++i) {
      const DecodeResult r = dec_.Push(buf[static_cast<std::size_t>(i)], &d);
      if (r == DecodeResult::kOk) {
        session.OnFrame(d);
      } else if (r != DecodeResult::kPartial) {
        session.OnRejected();
      }
    }
  }
}

}  // namespace svoc::board
