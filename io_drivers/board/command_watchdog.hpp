// The gate-driver board's missed-command watchdog (docs/BOARD_PROTOCOL.md section 5), one
// implementation for the board emulator (io_drivers/board/board_logic.hpp) and for svoc-plant's
// wall-clock loop (plant_hil/app/command_guard.hpp): the command answering measurement k is due
// before sample k is applied; after N_miss samples in a row that no command answered, the gates go
// off. Its clock is the sample counter, so it runs the same on board time, simulated time or a
// test's fake clock. Pure, allocation-free, noexcept.
#pragma once

#include <cstdint>

#include "io_drivers/board/board_protocol.hpp"

namespace svoc::board {

class CommandWatchdog {
 public:
  explicit CommandWatchdog(int miss_limit = kCmdMissLimit) noexcept
      : limit_(static_cast<std::uint64_t>(miss_limit < 1 ? 1 : miss_limit)) {}
  // Start counting at `first_sample` (as if the sample before it had been answered).
  void Arm(std::uint64_t first_sample) noexcept {
    next_due_ = first_sample;
    armed_ = true;
  }
  // A valid command answered `sample` (the newest one received is in force: it arms the watchdog).
  void OnCommand(std::uint64_t sample) noexcept {
    next_due_ = sample + 1;
    armed_ = true;
  }
  // Samples up to and including k that no command answered since the last one (0: not armed).
  std::uint64_t Misses(std::uint64_t k) const noexcept { return armed_ && k + 1 > next_due_ ? k + 1 - next_due_ : 0; }
  // N_miss of them in a row: the gates must be off for sample k.
  bool Expired(std::uint64_t k) const noexcept { return Misses(k) >= limit_; }
  bool armed() const noexcept { return armed_; }
  std::uint64_t limit() const noexcept { return limit_; }

 private:
  std::uint64_t limit_;
  std::uint64_t next_due_ = 0;
  bool armed_ = false;
};

}  // namespace svoc::board
