// The gate-driver board in the split mode (docs/BOARD_PROTOCOL.md section 9, docs/CONTROL_DESIGN.md
// section 13) driving the virtual plant: the board core's SplitBoard (trips, QSGs, SplitLoop, the v2
// frames) every sample on the plant's measurement, the measurement frames at every exchange sample,
// the v2 heartbeat (PROTO_VERSION 2, LINK_MODE) and the fault report over a SplitBoardTransport.
// Lock-step with the host: the host answers the measurement of exchange sample k with a reference
// valid from k + D (D = reference_delay_samples); the emulator waits for it (up to
// reference_wait_ns of wall-clock time) at sample k + D before applying that sample, so a run
// does not depend on the host's or the transport's timing. RunSample() is allocation-free.
// svoc-board-emu --mode split runs it over SocketCAN (can_split_link.hpp, split_emu.hpp).
//
// deliver_at_n0 (svoc-board-emu's lock-step HIL): the link delay in simulated time exactly as the
// simulator's link model (rt_app/sim/split_bench.hpp) has it. The reference frames received are held
// (in arrival order, up to kHeldFrames) and handed to the board in sample n0 - 1 = k + D - 1 (waited
// for there), so that the reference takes effect at n0 and the QSGs retune to its omega
// (SplitBoard::Background after sample n0 - 1) for sample n0: when the simulator's board sees it.
// Needs D >= 2 and a lossless link (each exchange's reference is the next group held).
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
  bool deliver_at_n0 = false;
};

struct SplitBoardEmulatorStats {
  std::uint64_t samples = 0, waits_timed_out = 0, heartbeats_rx = 0, heartbeats_wrong_mode = 0;
  std::uint64_t frames_rejected = 0, plant_errors = 0, held_overflow = 0;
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
  void DeliverHeld() noexcept;

  static constexpr int kHeldFrames = 64;

  plant::Plant& plant_;
  SplitBoardTransport& link_;
  SplitBoardEmulatorConfig cfg_;
  core::SplitBoard board_;
  CanEncoder enc_;
  CanDecoder dec_;
  SplitBoardEmulatorStats stats_;
  std::uint64_t n_ = 0;
  core::SplitFrame held_[kHeldFrames]{};
  int held_head_ = 0, held_n_ = 0;
};

}  // namespace svoc::board
