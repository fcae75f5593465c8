// The gate-driver board's safety and command logic (docs/BOARD_PROTOCOL.md section 5), apart from
// any transport or plant: which reference is applied each sample, when the gates are disabled
// (missing commands, heartbeat timeout, overcurrent, dc-link limits) and how they are re-armed.
// Pure, allocation-free, noexcept after construction. Time is board time (sample * period), so it
// runs lock-step with the controller on simulated time.
//
// Per sample n:  BeginSample(n, i, vdc) -> status for measurement n
//                OnCommand(...) / OnControllerHeartbeat(...) / OnRejectedFrame() as frames arrive
//                EndSample() -> the leg voltages and gate flag applied over [n, n + 1)
#pragma once

#include <array>
#include <cstdint>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/command_watchdog.hpp"

namespace svoc::board {

struct BoardLogicConfig {
  double sample_period_s = 50e-6;
  int cmd_miss_limit = kCmdMissLimit;          // N_miss
  double heartbeat_timeout_s = kHeartbeatTimeoutS;
  double trip_current_a = kTripCurrentA;
  double dc_overvoltage_v = 250.0;
  double dc_undervoltage_v = 150.0;
  double fault_repeat_s = 0.100;               // BOARD_FAULT repeated while latched
};

struct BoardOutput {
  std::array<double, 3> u_leg_v{};
  bool gates_enabled = false;
};

struct BoardLogicStats {
  std::uint64_t commands_ok = 0;
  std::uint64_t commands_late = 0;      // valid frame, but for another sample
  std::uint64_t frames_rejected = 0;    // decoder rejections reported by the transport
  std::uint64_t missed = 0;             // exchanges without a valid command
  std::uint64_t trips = 0;
  std::uint64_t saturated = 0;
};

class BoardLogic {
 public:
  explicit BoardLogic(const BoardLogicConfig& cfg = {}) : cfg_(cfg), cmd_watchdog_(cfg.cmd_miss_limit) {}

  std::uint16_t BeginSample(std::uint64_t sample, const std::array<double, 3>& i_inv_a, double v_dc_v) noexcept;
  void OnCommand(const CommandPayload& c) noexcept;
  void OnControllerHeartbeat() noexcept { last_hb_s_ = now_s_; hb_seen_ = true; }
  void OnRejectedFrame() noexcept;
  BoardOutput EndSample() noexcept;

  // A new trip, or the periodic repeat while latched: true once per report.
  bool TakeFaultReport(FaultPayload* out) noexcept;
  NodeState state() const noexcept;
  std::uint16_t status() const noexcept { return status_; }
  bool latched() const noexcept { return latched_; }
  bool has_command() const noexcept { return have_cmd_; }
  // The valid command accepted for the present sample (meaningful while has_command()).
  const CommandPayload& command() const noexcept { return cmd_; }
  double now_s() const noexcept { return now_s_; }
  std::uint8_t rx_errors() const noexcept {
    return static_cast<std::uint8_t>(stats_.frames_rejected > 255 ? 255 : stats_.frames_rejected);
  }
  const BoardLogicStats& stats() const noexcept { return stats_; }
  const BoardLogicConfig& config() const noexcept { return cfg_; }

 private:
  void Trip(FaultCode code, std::uint16_t bits) noexcept;
  BoardLogicConfig cfg_;
  std::uint64_t sample_ = 0;
  double now_s_ = 0.0;
  double v_dc_v_ = 0.0;
  double last_hb_s_ = 0.0;
  bool hb_seen_ = false;
  std::uint16_t status_ = 0;
  std::uint16_t trip_bits_ = 0;
  bool latched_ = false;
  bool armed_ = true;               // false after a trip until GATE_ENABLE 0 -> 1
  bool saw_disable_ = false;
  bool have_cmd_ = false;           // a valid command for the present sample
  bool have_last_ = false;          // a valid command ever (for the hold)
  CommandPayload cmd_{}, last_{};
  CommandWatchdog cmd_watchdog_;  // armed at the first sample
  bool rejected_this_sample_ = false;
  bool missed_last_ = false;
  bool fault_pending_ = false;
  double next_fault_repeat_s_ = 0.0;
  FaultPayload fault_{};
  BoardLogicStats stats_;
};

}  // namespace svoc::board
