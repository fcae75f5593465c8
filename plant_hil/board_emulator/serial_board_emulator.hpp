// The gate-driver board emulated on a serial link (a UART or one side of a pty pair): the serial
// variant of the protocol (COBS + CRC-16), the same BoardLogic and lock-step scheme as the SocketCAN
// emulator. RunSample() is allocation-free; Open() is not.
#pragma once

#include <cstdint>
#include <string>

#include "board_logic.hpp"
#include "serial_codec.hpp"
#include "serial_port.hpp"
#include "solver/plant.hpp"

namespace svoc::board {

struct SerialBoardEmulatorConfig {
  std::string device;                         // tty path, or:
  int adopt_fd = -1;                          // an open tty fd (e.g. a pty master), owned afterwards
  std::uint32_t baud = 5000000;
  std::int64_t command_wait_ns = 1000000000;  // lock-step wait for the command of a sample
  double heartbeat_period_s = kHeartbeatPeriodS;
  BoardLogicConfig logic{};
  // Called at the start of every sample, before the plant is measured (see CanBoardEmulatorConfig).
  void (*before_sample)(void* ctx, std::uint64_t sample) noexcept = nullptr;
  void* before_sample_ctx = nullptr;
};

struct SerialBoardEmulatorStats {
  std::uint64_t samples = 0, heartbeats_rx = 0, heartbeats_tx = 0, faults_tx = 0, tx_short = 0;
};

class SerialBoardEmulator {
 public:
  SerialBoardEmulator(plant::Plant& plant, SerialBoardEmulatorConfig cfg)
      : plant_(plant), cfg_(std::move(cfg)), logic_(cfg_.logic) {}
  bool Open(std::string* error);
  plant::StepStatus RunSample() noexcept;
  const BoardLogic& logic() const noexcept { return logic_; }
  const SerialBoardEmulatorStats& stats() const noexcept { return stats_; }
  const SerialDecodeStats& decode_stats() const noexcept { return dec_.stats(); }
  std::uint64_t sample() const noexcept { return sample_; }
  const plant::PlantMeasurements& last_measurement() const noexcept { return meas_; }
  const BoardOutput& last_output() const noexcept { return out_; }  // applied over the last sample

 private:
  void Send(const std::uint8_t* p, std::size_t n) noexcept;
  void Poll() noexcept;
  plant::Plant& plant_;
  SerialBoardEmulatorConfig cfg_;
  BoardLogic logic_;
  io::SerialPort port_;
  SerialEncoder enc_;
  SerialDecoder dec_;
  SerialBoardEmulatorStats stats_;
  std::uint64_t sample_ = 0;
  double next_hb_s_ = 0.0;
  plant::PlantMeasurements meas_{};
  BoardOutput out_{};
};

}  // namespace svoc::board
