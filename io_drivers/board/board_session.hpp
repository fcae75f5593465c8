// The board's side of the link (docs/BOARD_PROTOCOL.md sections 1, 5 and 7), apart from any
// transport or plant: per sample it builds the measurement to send (the board's status from
// BoardLogic), the board heartbeat every heartbeat period of board time and the fault report, routes
// the decoded controller frames (commands, heartbeats, rejections) to BoardLogic, and says what the
// board applies over the sample. Sans-IO: board time is sample * T_x, nothing is read or written, so
// it runs the same lock-step with the controller, on simulated time or in a test. Used by the board
// emulator over either transport (plant_hil/board_emulator/). Pure, allocation-free, noexcept.
//
// Per sample n:  BeginSample(values) -> the frames to send for sample n
//                OnFrame(...) / OnRejected() as frames arrive; has_command() ends the lock-step wait
//                EndSample() -> the leg voltages and gate flag applied over [n, n + 1)
//                OnPlantStep(ok) -> the next sample
#pragma once

#include <array>
#include <cstdint>

#include "io_drivers/board/board_logic.hpp"
#include "io_drivers/board/board_protocol.hpp"

namespace svoc::board {

struct BoardSessionConfig {
  double heartbeat_period_s = kHeartbeatPeriodS;
  BoardLogicConfig logic{};  // logic.sample_period_s is the board's T_x
};

// The frames of one sample: the measurement, a heartbeat when due, a fault report when one is pending.
struct BoardTx {
  MeasPayload meas{};
  bool heartbeat = false;
  HeartbeatPayload hb{};
  bool fault = false;
  FaultPayload fault_report{};
};

struct BoardSessionStats {
  std::uint64_t samples = 0;
  std::uint64_t heartbeats_rx = 0, heartbeats_tx = 0, faults_tx = 0;
  std::uint64_t plant_errors = 0;  // plant steps that did not succeed
};

class BoardSession {
 public:
  explicit BoardSession(const BoardSessionConfig& cfg = {}) noexcept
      : cfg_(cfg), logic_(cfg.logic, cfg.heartbeat_period_s) {}

  // A frame the decoder accepted: commands and controller heartbeats go to BoardLogic; frames for
  // the other side are ignored.
  void OnFrame(const Decoded& d) noexcept;
  // A frame the decoder rejected (counted; CMD_REJECTED in the next status).
  void OnRejected() noexcept { logic_.OnRejectedFrame(); }

  // The ADC values of sample n.
  BoardTx BeginSample(const SampleValues& values) noexcept;
  // The lock-step wait is over: a valid command answered the present sample.
  bool has_command() const noexcept { return logic_.has_command(); }
  BoardOutput EndSample() noexcept;
  // The plant stepped over the sample (ok = it did so without an error): on to the next sample.
  void OnPlantStep(bool ok) noexcept;

  std::uint64_t sample() const noexcept { return sample_; }
  const BoardLogic& logic() const noexcept { return logic_; }
  const BoardSessionStats& stats() const noexcept { return stats_; }
  const BoardOutput& last_output() const noexcept { return out_; }  // applied over the last sample

 private:
  BoardSessionConfig cfg_;
  BoardLogic logic_;
  BoardSessionStats stats_;
  BoardOutput out_{};
  std::uint64_t sample_ = 0;
};

}  // namespace svoc::board
