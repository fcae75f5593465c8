// The gate-driver board emulated on SocketCAN (vcan): speaks the board protocol (classic or FD),
// drives the virtual plant and enforces the board's safety behaviour (BoardLogic). Lock-step with
// the controller: each sample it sends the measurement, waits (up to command_wait_ns of wall-clock
// time) for the command answering it, and steps the plant one period with what BoardLogic applies.
// RunSample() is allocation-free; Open() is not.
#pragma once

#include <cstdint>
#include <string>

#include "board_logic.hpp"
#include "can_codec.hpp"
#include "can_socket.hpp"
#include "solver/plant.hpp"

namespace svoc::board {

struct CanBoardEmulatorConfig {
  std::string ifname = "vcan0";
  Variant variant = Variant::kFd;
  std::int64_t command_wait_ns = 1000000000;  // lock-step wait for the command of a sample
  double heartbeat_period_s = kHeartbeatPeriodS;
  BoardLogicConfig logic{};                   // logic.sample_period_s must be the plant's Ts
  // Called at the start of every sample, before the plant is measured (e.g. to apply a scenario's
  // grid events at that sample). Must be real-time safe. nullptr: none.
  void (*before_sample)(void* ctx, std::uint64_t sample) noexcept = nullptr;
  void* before_sample_ctx = nullptr;
};

struct CanBoardEmulatorStats {
  std::uint64_t samples = 0;
  std::uint64_t heartbeats_rx = 0, heartbeats_tx = 0, faults_tx = 0;
  std::uint64_t tx_dropped = 0;
  std::uint64_t plant_errors = 0;
};

class CanBoardEmulator {
 public:
  CanBoardEmulator(plant::Plant& plant, CanBoardEmulatorConfig cfg) : plant_(plant), cfg_(std::move(cfg)), logic_(cfg_.logic) {}
  bool Open(std::string* error);
  // One lock-step sample. Returns the plant's step status.
  plant::StepStatus RunSample() noexcept;
  const BoardLogic& logic() const noexcept { return logic_; }
  const CanBoardEmulatorStats& stats() const noexcept { return stats_; }
  const CanDecodeStats& decode_stats() const noexcept { return dec_.stats(); }
  std::uint64_t sample() const noexcept { return sample_; }
  const plant::PlantMeasurements& last_measurement() const noexcept { return meas_; }
  const BoardOutput& last_output() const noexcept { return out_; }  // applied over the last sample

 private:
  void Send(const CanFrame& f) noexcept;
  void Poll() noexcept;
  plant::Plant& plant_;
  CanBoardEmulatorConfig cfg_;
  BoardLogic logic_;
  io::CanSocket sock_;
  CanEncoder enc_;
  CanDecoder dec_;
  CanBoardEmulatorStats stats_;
  plant::PlantMeasurements meas_{};
  BoardOutput out_{};
  std::uint64_t sample_ = 0;
  double next_hb_s_ = 0.0;
};

}  // namespace svoc::board
