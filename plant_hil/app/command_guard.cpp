#include "plant_hil/app/command_guard.hpp"

#include <cmath>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"

namespace svoc::plant_app {

bool CommandGuard::Accept(const svoc_lcm::command_t& m, io::Command* out) noexcept {
  io::Command c;
  bool ok = io::FromLcm(m, &c);
  for (int x = 0; x < 3; ++x) ok = ok && std::isfinite(c.v_inv_ref_v[x]) && std::isfinite(c.modulation[x]);
  if (!ok) {
    ++rejected_;
    return false;
  }
  *out = c;
  return true;
}

std::uint32_t CommandGuard::BoardStatus(const std::array<double, 3>& i_inv_a) noexcept {
  const std::uint32_t oc_bits[3] = {board::status::kTripOcA, board::status::kTripOcB, board::status::kTripOcC};
  over_ = false;
  for (int x = 0; x < 3; ++x) {
    if (std::fabs(i_inv_a[x]) > trip_a_ || !std::isfinite(i_inv_a[x])) {
      over_ = true;
      if (!latched_) ++trips_;
      if (!latched_) saw_disable_ = false;
      latched_ = true;
      trip_bits_ |= oc_bits[x];
    }
  }
  return latched_ ? (trip_bits_ | board::status::kTripLatched) : 0u;
}

bool CommandGuard::Gate(bool gates_requested) noexcept {
  if (latched_) {
    if (!gates_requested) saw_disable_ = true;
    if (gates_requested && saw_disable_ && !over_) {  // re-armed: the cause is gone, 0 -> 1 edge
      latched_ = false;
      trip_bits_ = 0;
    }
  }
  return gates_requested && !latched_;
}

std::uint32_t PlantCommandWatchdog::board_status() const noexcept {
  return timed_out_ ? board::status::kTripCmdTimeout : 0u;
}

}  // namespace svoc::plant_app
