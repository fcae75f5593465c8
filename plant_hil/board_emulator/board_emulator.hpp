// The gate-driver board emulated over a BoardTransport (SocketCAN or serial), driving the virtual
// plant with the board's session and safety logic (BoardSession, BoardLogic). Lock-step with the
// controller: each sample it sends the measurement, waits (up to command_wait_ns of wall-clock
// time) for the command answering it, and steps the plant one period with what BoardLogic applies.
// RunSample() is allocation-free.
#pragma once

#include <cstdint>

#include "io_drivers/board/board_session.hpp"
#include "plant_hil/board_emulator/board_transport.hpp"
#include "plant_hil/solver/plant.hpp"

namespace svoc::board {

struct BoardEmulatorConfig {
  std::int64_t command_wait_ns = 1000000000;  // lock-step wait for the command of a sample
  double heartbeat_period_s = kHeartbeatPeriodS;
  BoardLogicConfig logic{};                   // logic.sample_period_s must be the plant's Ts
  // Called at the start of every sample, before the plant is measured (e.g. to apply a scenario's
  // grid events at that sample). Must be real-time safe. nullptr: none.
  void (*before_sample)(void* ctx, std::uint64_t sample) noexcept = nullptr;
  void* before_sample_ctx = nullptr;
};

class BoardEmulator {
 public:
  BoardEmulator(plant::Plant& plant, BoardTransport& link, const BoardEmulatorConfig& cfg)
      : plant_(plant), link_(link), cfg_(cfg), session_(BoardSessionConfig{cfg.heartbeat_period_s, cfg.logic}) {}
  bool Open(std::string* error) { return link_.Open(error); }
  // One lock-step sample. Returns the plant's step status.
  plant::StepStatus RunSample() noexcept;
  const BoardSession& session() const noexcept { return session_; }
  const BoardLogic& logic() const noexcept { return session_.logic(); }
  const BoardSessionStats& stats() const noexcept { return session_.stats(); }
  std::uint64_t sample() const noexcept { return session_.sample(); }
  const plant::PlantMeasurements& last_measurement() const noexcept { return meas_; }
  const BoardOutput& last_output() const noexcept { return session_.last_output(); }  // applied over the last sample

 private:
  plant::Plant& plant_;
  BoardTransport& link_;
  BoardEmulatorConfig cfg_;
  BoardSession session_;
  plant::PlantMeasurements meas_{};
};

}  // namespace svoc::board
