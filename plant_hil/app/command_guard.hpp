// The virtual plant's own gate-driver protections, the board's (docs/BOARD_PROTOCOL.md section 5,
// plant_hil/board_emulator/board_logic.hpp) for the commands that reach svoc-plant over LCM, which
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

}  // namespace svoc::plant_app
