// The virtual plant's own gate-driver protections, the board's (docs/BOARD_PROTOCOL.md section 5,
// io_drivers/board/board_logic.hpp) for the commands that reach svoc-plant over LCM, which
// anyone on the control bus can publish:
//
//   * a command with a non-finite reference or a negative sample is rejected and counted, never
//     applied: the last good command stays in force (the board rejects an undecodable frame and holds
//     its last reference). A NaN reference would otherwise reach the solver and end the run.
//   * overcurrent: |i_inv| > trip_current_a (the board's I_trip, board::kTripCurrentA = 30 A) on any
//     phase disables the gates, latched. The measurement's board_status then carries TRIP_OC_x |
//     TRIP_LATCHED, so svoc-rt mirrors it (trip 9 "board") exactly as with the real board. It re-arms
//     like the board: the current back under the limit and a gate-enable 0 -> 1 edge in the commands
//     (after the operator reset svoc-rt synchronises with the gates off, then enables them).
//     (The bridge's output is bounded at +-v_dc / 2 by the plant model itself, but a forged +-1e6 V
//     command still drove 65 A through the filter without this trip.)
//
// Per sample: BoardStatus(i_inv) when the measurement is taken; Gate(command) for what is applied.
// Pure, allocation-free, noexcept; no time in it (the trip is per sample, as on the board).
#pragma once

#include <array>
#include <cstdint>

#include <svoc_lcm/command_t.hpp>

#include "io_drivers/board/command_watchdog.hpp"
#include "io_drivers/frontend.hpp"

namespace svoc::plant_app {

class CommandGuard {
 public:
  explicit CommandGuard(double trip_current_a) : trip_a_(trip_current_a) {}
  // A received command_t: true (and *out) if it may be applied; false = rejected and counted.
  bool Accept(const svoc_lcm::command_t& m, io::Command* out) noexcept;
  // The protections on the sample's measured currents; returns the measurement's board_status bits.
  std::uint32_t BoardStatus(const std::array<double, 3>& i_inv_a) noexcept;
  // The gate flag actually applied for `gates_requested` (false while latched; tracks the re-arm edge).
  bool Gate(bool gates_requested) noexcept;
  bool latched() const noexcept { return latched_; }
  std::uint64_t rejected() const noexcept { return rejected_; }
  std::uint64_t trips() const noexcept { return trips_; }

 private:
  double trip_a_;
  bool latched_ = false, saw_disable_ = false, over_ = false;
  std::uint32_t trip_bits_ = 0;
  std::uint64_t rejected_ = 0, trips_ = 0;
};

// svoc-plant's wall-clock command watchdog, the board's (board::CommandWatchdog): judged before each
// step k against the newest accepted command. N_miss samples without one -> the gates are off and
// the measurements say CMD_TIMEOUT; not latched: the next fresh command (from a restarted svoc-rt that
// synchronises with its gates off) re-enables them. Before the first command the gates are off
// too, but that is not a timeout. Pure, allocation-free, noexcept: its clock is the sample counter.
class PlantCommandWatchdog {
 public:
  explicit PlantCommandWatchdog(int miss_limit) noexcept : wd_(miss_limit) {}
  void OnCommand(std::uint64_t sample) noexcept { wd_.OnCommand(sample); }
  // Before step k: true = the newest command may be applied, false = gates off.
  bool Judge(std::uint64_t k) noexcept {
    const bool fresh = wd_.armed() && !wd_.Expired(k);
    const bool timed_out = wd_.armed() && !fresh;
    if (timed_out) {
      if (!timed_out_) ++timeouts_;
      ++timeout_samples_;
    }
    timed_out_ = timed_out;
    return fresh;
  }
  // measurement_t.board_status bits of the watchdog (CMD_TIMEOUT while timed out).
  std::uint32_t board_status() const noexcept;
  std::uint64_t timeouts() const noexcept { return timeouts_; }                // silences
  std::uint64_t timeout_samples() const noexcept { return timeout_samples_; }  // samples with the gates off

 private:
  board::CommandWatchdog wd_;
  bool timed_out_ = false;
  std::uint64_t timeouts_ = 0, timeout_samples_ = 0;
};

}  // namespace svoc::plant_app
