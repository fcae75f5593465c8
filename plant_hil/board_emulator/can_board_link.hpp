// The board emulator's SocketCAN transport (classic or FD variant, docs/BOARD_PROTOCOL.md section 3):
// receives the controller's heartbeat and command ids, sends the board's frames.
#pragma once

#include <cstdint>
#include <string>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/can/can_socket.hpp"
#include "plant_hil/board_emulator/board_transport.hpp"

namespace svoc::board {

struct CanBoardLinkConfig {
  std::string ifname = "vcan0";
  Variant variant = Variant::kFd;
};

class CanBoardLink final : public BoardTransport {
 public:
  explicit CanBoardLink(CanBoardLinkConfig cfg) : cfg_(std::move(cfg)) {}
  bool Open(std::string* error) override;
  void Send(const BoardTx& tx) noexcept override;
  void Poll(BoardSession& session) noexcept override;
  void WaitReadable(std::int64_t timeout_ns) noexcept override { sock_.WaitReadable(timeout_ns); }
  std::uint64_t tx_dropped() const noexcept override { return tx_dropped_; }
  const CanDecodeStats& decode_stats() const noexcept { return dec_.stats(); }

 private:
  void SendFrame(const CanFrame& f) noexcept;
  CanBoardLinkConfig cfg_;
  io::CanSocket sock_;
  CanEncoder enc_;
  CanDecoder dec_;
  std::uint64_t tx_dropped_ = 0;
};

}  // namespace svoc::board
