#include "plant_hil/board_emulator/can_split_link.hpp"

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/core/split_frames.hpp"

namespace svoc::board {

namespace {
constexpr std::uint32_t kSffOnly = 0x7FF | 0x80000000U | 0x40000000U;  // id bits + CAN_EFF_FLAG + CAN_RTR_FLAG
}  // namespace

bool CanSplitLink::Open(std::string* error) {
  io::CanSocketConfig c;
  c.ifname = ifname_;
  c.fd = fd_;
  // Controller -> board: the heartbeat and the split references (classic 0x140 .. 0x144, FD 0x148).
  c.filters = {{id::kCtrlHeartbeat, kSffOnly}, {core::split_id::kRefClassic0, kSffOnly & ~0xFu}};
  return sock_.Open(c, error);
}

bool CanSplitLink::Receive(CanFrame* f) noexcept {
  io::CanRxFrame rx;
  for (;;) {
    const io::CanRxKind k = sock_.Receive(&rx);
    if (k == io::CanRxKind::kData) {
      *f = rx.frame;
      return true;
    }
    if (k != io::CanRxKind::kError) return false;  // error frames are counted by the socket; skip them
  }
}

}  // namespace svoc::board
