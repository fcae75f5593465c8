// The one table of the names the programs, the scenario files and scripts/report.py share: the
// controllers (--controller, a scenario's `controller`, an acceptance criterion's `controllers`), the
// plant solvers (--solver, [plant] solver) and the trip causes (an acceptance criterion's
// `expect`, the reports). Each list is indexed by its code: control::ControllerKind,
// plant::PlantSolverKind, control::TripCause (the `trip_cause` of lcm_types/status_t.lcm).
// Header-only, no dependencies, so the controller core, the scenario model and every tool use the
// same table; `svoc-sim --list-names` prints it for the scripts.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

namespace svoc::names {

// control::ControllerKind order.
inline constexpr std::array<std::string_view, 3> kControllers{"svoc", "svoc-noest", "baseline"};
// plant::PlantSolverKind order.
inline constexpr std::array<std::string_view, 2> kSolvers{"arkode", "exact"};
// control::TripCause order (0 = not tripped).
inline constexpr std::array<std::string_view, 11> kTripCauses{
    "none",                   // kNone
    "overcurrent",            // kOvercurrent
    "dc-link undervoltage",   // kDcUndervoltage
    "dc-link overvoltage",    // kDcOvervoltage
    "PCC overvoltage",        // kPccOvervoltage
    "loss of synchronism",    // kLossOfSync
    "stale measurements",     // kStaleMeasurements
    "measurement timeout",    // kMeasurementTimeout
    "RT overrun",             // kOverrun
    "board",                  // kBoardTrip
    "frequency out of range"  // kFrequencyOutOfRange
};

// The index of `name` in `table`, or -1.
template <std::size_t N>
constexpr int IndexOf(const std::array<std::string_view, N>& table, std::string_view name) noexcept {
  for (std::size_t k = 0; k < N; ++k)
    if (table[k] == name) return static_cast<int>(k);
  return -1;
}

// The name of code `k` in `table`, or "?" (a string literal: the views point at literals).
template <std::size_t N>
constexpr const char* NameOf(const std::array<std::string_view, N>& table, int k) noexcept {
  return k >= 0 && static_cast<std::size_t>(k) < N ? table[static_cast<std::size_t>(k)].data() : "?";
}

}  // namespace svoc::names
