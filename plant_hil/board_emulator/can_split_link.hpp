// The split mode's SocketCAN transport for SplitBoardEmulator (docs/BOARD_PROTOCOL.md section 9):
// receives the controller's heartbeat and the split reference ids (0x140 .. 0x14F), sends the board's
// measurement, heartbeat and fault frames (FD split frames with bit-rate switching, split_can.hpp).
// Open() is not real-time safe; Send / Receive / WaitReadable are (allocation-free, non-blocking
// except WaitReadable up to its timeout).
#pragma once

#include <cstdint>
#include <string>

#include "io_drivers/can/can_socket.hpp"
#include "plant_hil/board_emulator/split_board_emulator.hpp"

namespace svoc::board {

class CanSplitLink final : public SplitBoardTransport {
 public:
  CanSplitLink(std::string ifname, bool fd) : ifname_(std::move(ifname)), fd_(fd) {}
  bool Open(std::string* error);
  void Send(const CanFrame& f) noexcept override {
    if (!sock_.Send(f)) ++tx_dropped_;
  }
  bool Receive(CanFrame* f) noexcept override;
  void WaitReadable(std::int64_t timeout_ns) noexcept override { sock_.WaitReadable(timeout_ns); }
  std::uint64_t tx_dropped() const noexcept { return tx_dropped_; }
  const io::CanSocketStats& socket_stats() const noexcept { return sock_.stats(); }

 private:
  std::string ifname_;
  bool fd_;
  io::CanSocket sock_;
  std::uint64_t tx_dropped_ = 0;
};

}  // namespace svoc::board
