// The board's whole split mode in one object (docs/CONTROL_DESIGN.md section 13, docs/BOARD_PROTOCOL.md
// section 9), the sequence the core README's "Porting" describes: per sample the hardware-speed trips
// and the heartbeat timeout (BoardCore), the nine QSGs (BoardQsg), the inner loops and the modulator
// (SplitLoop); at every exchange sample (n % divider == 0) the measurement frames (SplitEncoder); the
// controller's reference frames decoded and checked (SplitDecoder) and handed to SplitLoop.
//
// Gate logic: BoardCore's (trips latched, the GATE_ENABLE 0 -> 1 re-arm, the dc-link limits). While
// the reference in force is fresh, every sample counts as answered with the reference's GATE_ENABLE
// (BoardCore::OnCommand for that sample; before the first reference, answered with the gates off),
// so BoardCore's missed-command watchdog becomes the split's:
// N_miss samples after the reference went stale (SplitLoop's hold limit) the board trips
// (TRIP_CMD_TIMEOUT, latched). The gates switch when BoardCore allows them, the reference asks for
// them and is fresh, and the dc link is charged (SplitOutput::gate_request).
//
// Per sample n:  BeginSample(n, adc values) -> the frames to send for sample n (tx())
//                OnFrame(...) / OnControllerHeartbeat() / OnRejectedFrame() as frames arrive
//                EndSample() -> the leg voltages, duties and gate flag applied over [n, n + 1)
// Main loop:     Background() (the QSG retune for a new omega; outside the sample interrupt); once
//                before the first sample (it tunes the QSGs to omega0 so that the first measurements
//                already carry phasors the host can synchronise to).
// Freestanding (README.md here): no heap, no exceptions, no OS; <stdint.h> only.
#pragma once

#include <stdint.h>

#include "io_drivers/board/core/board_core.hpp"
#include "io_drivers/board/core/board_qsg.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "io_drivers/board/core/split_loop.hpp"

namespace svoc::board::core {

struct SplitBoardConfig {
  Config core{};
  SplitConfig split{};
  QsgConfig qsg{};
  uint32_t divider = 8;                  // exchange every divider-th sample (20 kHz / divider)
  SplitVariant variant = SplitVariant::kFd;
  float kp_v = 0.25f;                    // A/V: the board's own proportional voltage gain (kp_v_s = kp_v s)
  float omega0_rad_s = 314.15927f;       // the QSGs' tuning until the first reference (nominal 50 Hz)
};

// The frames of one sample: the split measurement at an exchange sample (frames[0 .. n_frames)),
// the board heartbeat when due, a fault report when one is pending.
struct SplitBoardTx {
  int n_frames = 0;
  SplitFrame frames[kSplitMeasFrames];
  bool heartbeat = false;
  Heartbeat hb{};
  bool fault = false;
  FaultReport fault_report{};
};

struct SplitBoardOutput {
  float u_leg_v[3] = {0.0f, 0.0f, 0.0f};  // m V_dc/2 (0 while the gates are off)
  float duty[3] = {0.5f, 0.5f, 0.5f};
  bool gates_enabled = false;
};

class SplitBoard {
 public:
  constexpr explicit SplitBoard(const SplitBoardConfig& cfg = SplitBoardConfig{}) noexcept
      : cfg_(cfg), core_(cfg.core), qsg_(cfg.qsg), split_(cfg.split), dec_(cfg.kp_v) {}

  // Sample n's ADC values (A, V; v_pcc, v_grid to the dc midpoint; V_dc total).
  const SplitBoardTx& BeginSample(uint64_t n, const float i_inv_a[3], const float v_pcc_v[3], const float v_grid_v[3],
                                  float v_dc_v) noexcept;
  // A received CAN frame: split reference frames are decoded here (others ignored, rejections counted).
  void OnFrame(const SplitFrame& f) noexcept;
  // A valid controller heartbeat (v1's CTRL_HEARTBEAT, decoded by the caller with version 2 / split mode).
  void OnControllerHeartbeat() noexcept { core_.OnControllerHeartbeat(); }
  // A frame the caller's decoder rejected (heartbeat with a bad counter, ...).
  void OnRejectedFrame() noexcept { core_.OnRejectedFrame(); }
  const SplitBoardOutput& EndSample() noexcept;
  // Outside the sample interrupt: retune the QSGs to the newest reference's omega when it moved.
  void Background() noexcept;

  const SplitBoardTx& tx() const noexcept { return tx_; }
  const SplitBoardOutput& output() const noexcept { return out_; }
  const BoardCore& core() const noexcept { return core_; }
  const BoardQsg& qsg() const noexcept { return qsg_; }
  const SplitLoop& split() const noexcept { return split_; }
  const SplitDecoder& decoder() const noexcept { return dec_; }
  const SplitEncoder& encoder() const noexcept { return enc_; }
  const SplitBoardConfig& config() const noexcept { return cfg_; }

 private:
  SplitBoardConfig cfg_;
  BoardCore core_;
  BoardQsg qsg_;
  SplitLoop split_;
  SplitDecoder dec_;
  SplitEncoder enc_{};
  SplitBoardTx tx_{};
  SplitBoardOutput out_{};
  uint64_t n_ = 0;
  float i_[3] = {0.0f, 0.0f, 0.0f}, v_pcc_[3] = {0.0f, 0.0f, 0.0f}, v_dc_ = 0.0f;
  float newest_omega_ = 0.0f;
  bool have_omega_ = false;
};

}  // namespace svoc::board::core
