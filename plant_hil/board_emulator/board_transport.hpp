// The board emulator's link to the controller, whatever carries it: SocketCAN (CanBoardLink) or a
// serial line (SerialBoardLink). A transport only encodes, sends, receives and decodes; what the
// frames mean is BoardSession's (io_drivers/board/board_session.hpp). Open() is not real-time safe;
// the rest is (allocation-free, non-blocking except WaitReadable up to its timeout).
#pragma once

#include <cstdint>
#include <string>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/board_session.hpp"

namespace svoc::board {

class BoardTransport {
 public:
  virtual ~BoardTransport() = default;
  virtual bool Open(std::string* error) = 0;
  // Sends the frames of one sample (measurement, then heartbeat and fault report when present).
  virtual void Send(const BoardTx& tx) noexcept = 0;
  // Hands every frame received so far to the session (accepted ones decoded, rejected ones counted).
  virtual void Poll(BoardSession& session) noexcept = 0;
  // Waits until a frame may be readable or timeout_ns passes.
  virtual void WaitReadable(std::int64_t timeout_ns) noexcept = 0;
  // Frames that could not be sent whole (queue full, short write).
  virtual std::uint64_t tx_dropped() const noexcept = 0;
};

}  // namespace svoc::board
