// The gate-driver board's safety and command logic (docs/BOARD_PROTOCOL.md section 5) for the board
// emulator: an adapter of the portable board core (io_drivers/board/core/board_core.hpp, the code a
// board's MCU runs) to the protocol's payloads in physical units. Every decision (which reference is
// applied each sample, when the gates are disabled: missing commands, heartbeat timeout,
// overcurrent, dc-link limits, how they are re-armed; heartbeat and fault-report timing) is the
// core's, made in float32 on the sample counter. The values pass through unchanged: a command's
// reference is kept in the protocol's representation (int16 raw) and the leg voltage given to the
// plant is computed from it in double exactly as the decoder computes it (raw * scale, times V_dc/2
// in modulation mode), or +-V_dc/2 where the core clamps the leg.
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
#include "io_drivers/board/core/board_core.hpp"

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

using BoardLogicStats = core::Counters;  // commands_ok, commands_late, frames_rejected, missed, trips, saturated

// The core's configuration from the emulator's (times in seconds -> sample counts).
core::Config ToCoreConfig(const BoardLogicConfig& cfg, double heartbeat_period_s = kHeartbeatPeriodS) noexcept;

class BoardLogic {
 public:
  explicit BoardLogic(const BoardLogicConfig& cfg = {}, double heartbeat_period_s = kHeartbeatPeriodS) noexcept
      : cfg_(cfg), core_(ToCoreConfig(cfg, heartbeat_period_s)) {}

  std::uint16_t BeginSample(std::uint64_t sample, const std::array<double, 3>& i_inv_a, double v_dc_v) noexcept;
  void OnCommand(const CommandPayload& c) noexcept;
  void OnControllerHeartbeat() noexcept { core_.OnControllerHeartbeat(); }
  void OnRejectedFrame() noexcept { core_.OnRejectedFrame(); }
  BoardOutput EndSample() noexcept;

  // After BeginSample: the board heartbeat when it is due with this measurement.
  bool TakeHeartbeat(HeartbeatPayload* out) noexcept;
  // A new trip, or the periodic repeat while latched: true once per report.
  bool TakeFaultReport(FaultPayload* out) noexcept;
  NodeState state() const noexcept { return static_cast<NodeState>(core_.state()); }
  std::uint16_t status() const noexcept { return core_.status(); }
  bool latched() const noexcept { return core_.latched(); }
  bool has_command() const noexcept { return core_.has_command(); }
  // The valid command accepted for the present sample, as decoded (meaningful while has_command()).
  const CommandPayload& command() const noexcept { return cmd_; }
  double now_s() const noexcept { return static_cast<double>(core_.sample()) * cfg_.sample_period_s; }
  std::uint8_t rx_errors() const noexcept { return core_.rx_errors(); }
  const BoardLogicStats& stats() const noexcept { return core_.counters(); }
  const BoardLogicConfig& config() const noexcept { return cfg_; }
  const core::BoardCore& core() const noexcept { return core_; }

 private:
  BoardLogicConfig cfg_;
  core::BoardCore core_;
  double v_dc_v_ = 0.0;     // this sample's dc link as measured (the clamp value)
  CommandPayload cmd_{};
};

}  // namespace svoc::board
