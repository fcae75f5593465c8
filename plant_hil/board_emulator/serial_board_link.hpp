// The board emulator's serial transport (a UART or one side of a pty pair; COBS + CRC-16 frames,
// docs/BOARD_PROTOCOL.md section 4).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "io_drivers/board/serial_codec.hpp"
#include "io_drivers/serial/serial_port.hpp"
#include "plant_hil/board_emulator/board_transport.hpp"

namespace svoc::board {

struct SerialBoardLinkConfig {
  std::string device;            // tty path, or:
  int adopt_fd = -1;             // an open tty fd (e.g. a pty master), owned afterwards
  std::uint32_t baud = 5000000;
};

class SerialBoardLink final : public BoardTransport {
 public:
  explicit SerialBoardLink(SerialBoardLinkConfig cfg) : cfg_(std::move(cfg)) {}
  bool Open(std::string* error) override;
  void Send(const BoardTx& tx) noexcept override;
  void Poll(BoardSession& session) noexcept override;
  void WaitReadable(std::int64_t timeout_ns) noexcept override { port_.WaitReadable(timeout_ns); }
  std::uint64_t tx_dropped() const noexcept override { return tx_short_; }
  const SerialDecodeStats& decode_stats() const noexcept { return dec_.stats(); }

 private:
  void Write(const std::uint8_t* p, std::size_t n) noexcept;
  SerialBoardLinkConfig cfg_;
  io::SerialPort port_;
  SerialEncoder enc_;
  SerialDecoder dec_;
  std::uint64_t tx_short_ = 0;
};

}  // namespace svoc::board
