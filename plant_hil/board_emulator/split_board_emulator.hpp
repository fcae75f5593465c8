// The gate-driver board in the split mode (docs/BOARD_PROTOCOL.md section 9, docs/CONTROL_DESIGN.md
// section 13) driving the virtual plant: the board core's SplitBoard (trips, QSGs, SplitLoop, the v2
// frames) every sample on the plant's measurement, the measurement frames at every exchange sample,
// the v2 heartbeat (PROTO_VERSION 2, LINK_MODE) and the fault report over a SplitBoardTransport.
// Lock-step with the host: the host answers the measurement of exchange sample k with a reference
// valid from k + D (D = reference_delay_samples); the emulator waits for it (up to
// reference_wait_ns of wall-clock time) at sample k + D before applying that sample, so a run
// does not depend on the host's or the transport's timing. RunSample() is allocation-free.
// Not yet a mode of svoc-board-emu (its CAN transport and CLI are later work): used in-process.
#pragma once

#include <cstdint>
#include <string>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/core/split_board.hpp"
#include "plant_hil/solver/plant.hpp"

namespace svoc::board {

// Carries CAN frames both ways (SocketCAN, or an in-memory loopback in tests).
class SplitBoardTransport {
 public:
  virtual ~SplitBoardTransport() = default;
  virtual void Send(const CanFrame& f) noexcept = 0;
  virtual bool Receive(CanFrame* f) noexcept = 0;  // non-blocking: false when nothing is pending
  virtual void WaitReadable(std::int64_t timeout_ns) noexcept = 0;
};

struct SplitBoardEmulatorConfig {
  core::SplitBoardConfig board{};
  std::uint32_t reference_delay_samples = 4;  // D: < 3 board.divider (SplitLoop keeps three pending)
  std::int64_t reference_wait_ns = 1000000000;
};

struct SplitBoardEmulatorStats {
  std::uint64_t samples = 0, waits_timed_out = 0, heartbeats_rx = 0, heartbeats_wrong_mode = 0;
  std::uint64_t frames_rejected = 0, plant_errors = 0;
};

class SplitBoardEmulator {
 public:
  SplitBoardEmulator(plant::Plant& plant, SplitBoardTransport& link, const SplitBoardEmulatorConfig& cfg) noexcept
      : plant_(plant), link_(link), cfg_(cfg), board_(cfg.board) {
    board_.Background();  // the QSGs tuned to the nominal omega before the first sample
  }
  plant::StepStatus RunSample() noexcept;
  const core::SplitBoard& board() const noexcept { return board_; }
  const SplitBoardEmulatorStats& stats() const noexcept { return stats_; }
  std::uint64_t sample() const noexcept { return n_; }
  LinkMode link_mode() const noexcept {
    return cfg_.board.variant == core::SplitVariant::kFd ? LinkMode::kSplitFd : LinkMode::kSplitClassic;
  }

 private:
  void Poll() noexcept;
  void SendTx(const core::SplitBoardTx& tx) noexcept;

  plant::Plant& plant_;
  SplitBoardTransport& link_;
  SplitBoardEmulatorConfig cfg_;
  core::SplitBoard board_;
  CanEncoder enc_;
  CanDecoder dec_;
  SplitBoardEmulatorStats stats_;
  std::uint64_t n_ = 0;
};

}  // namespace svoc::board
