#include "plant_hil/board_emulator/can_board_link.hpp"

#include <array>

namespace svoc::board {

namespace {
constexpr std::uint32_t kSffOnly = 0x7FF | 0x80000000U | 0x40000000U;  // id bits + CAN_EFF_FLAG + CAN_RTR_FLAG
}  // namespace

bool CanBoardLink::Open(std::string* error) {
  io::CanSocketConfig c;
  c.ifname = cfg_.ifname;
  c.fd = cfg_.variant == Variant::kFd;
  // Controller -> board ids: the heartbeat and the four command ids 0x100..0x103.
  c.filters = {{id::kCtrlHeartbeat, kSffOnly}, {id::kCmdVref, kSffOnly & ~0x3u}};
  return sock_.Open(c, error);
}

void CanBoardLink::SendFrame(const CanFrame& f) noexcept {
  if (!sock_.Send(f)) ++tx_dropped_;
}

void CanBoardLink::Send(const BoardTx& tx) noexcept {
  std::array<CanFrame, 4> f{};
  const int n = enc_.EncodeMeasurement(tx.meas, cfg_.variant, f.data());
  for (int k = 0; k < n; ++k) SendFrame(f[static_cast<std::size_t>(k)]);
  if (tx.heartbeat) {
    enc_.EncodeHeartbeat(tx.hb, true, f.data());
    SendFrame(f[0]);
  }
  if (tx.fault) {
    enc_.EncodeFault(tx.fault_report, f.data());
    SendFrame(f[0]);
  }
}

void CanBoardLink::Poll(BoardSession& session) noexcept {
  io::CanRxFrame rx;
  Decoded d;
  while (sock_.Receive(&rx) == io::CanRxKind::kData) {
    const DecodeResult r = dec_.Decode(rx.frame, &d);
    if (r == DecodeResult::kOk) {
      session.OnFrame(d);
    } else if (r != DecodeResult::kPartial) {
      session.OnRejected();
    }
  }
}

}  // namespace svoc::board
