// Protection of the inverter, checked every sample BEFORE the control law (Step of controller.hpp):
//   * instantaneous overcurrent per phase: |i_inv,x| > oc_trip_a (above the limiter's sqrt2*Imax),
//   * dc link under / over voltage: v_dc outside [vdc_min_v, vdc_max_v],
//   * PCC over-voltage: QSG amplitude of a phase above v_pcc_max_pu * sqrt2*Vn for v_pcc_max_s,
//   * frequency out of range: for longer than f_range_s, the S-VOC frequency outside
//     [f_min_hz, f_max_hz] (under- / over-frequency; inside the range the controller rides through),
//   * loss of synchronism (pole slipping: the oscillator cannot follow the grid): the angle between
//     the positive-sequence oscillator and the positive sequence of the measured grid voltage,
//     unwrapped and integrated with a leak (slip_leak_s), reaches slip_cycles full turns,
//   * stale measurements: max_bad_samples consecutive samples that were repeated, out of order or
//     not finite,
//   * (from the process, Controller::TripExternal) measurement timeout: the plant / board stopped
//     sending; overrun: the RT loop missed max_consecutive_overruns deadlines in a row.
// A trip LATCHES: the gates stay off and the controller holds its safe state until an explicit
// operator reset (Controller::ResetTrip). The first cause is recorded with the offending value.
// Real-time safe: noexcept, allocation-free. Describe() allocates (not for the RT thread).
#pragma once

#include <cstdint>
#include <string>

#include "rt_app/control/params.hpp"

namespace svoc::control {

enum class TripCause : std::uint8_t {
  kNone = 0,
  kOvercurrent = 1,
  kDcUndervoltage = 2,
  kDcOvervoltage = 3,
  kPccOvervoltage = 4,
  kLossOfSync = 5,
  kStaleMeasurements = 6,
  kMeasurementTimeout = 7,  // set by the process (svoc-rt), not by Step: no measurement arrived for
                            // [rt] meas_timeout_periods periods (wall clock) / lockstep_timeout_ms
  kOverrun = 8,             // set by svoc-rt: the RT loop's overrun policy tripped
  kBoardTrip = 9,           // set by svoc-rt: the gate-driver board reports a latched trip of its own
                            // (TRIP_LATCHED in its status: missed commands, heartbeat, overcurrent...)
  kFrequencyOutOfRange = 10,  // the oscillator's frequency outside [f_min_hz, f_max_hz] (under- /
                              // over-frequency protection)
};
inline constexpr TripCause kLastTripCause = TripCause::kFrequencyOutOfRange;  // highest value in use

struct TripInfo {
  TripCause cause = TripCause::kNone;
  int phase = -1;            // 0..2 where it applies
  double value = 0.0;        // the offending value (A, V, Hz or number of samples)
  double limit = 0.0;        // the limit it crossed
  std::uint64_t sample = 0;  // measurement sample at the trip
  // A count that trips when it REACHES its limit (value >= limit, e.g. 3 bad samples of 3 allowed in a
  // row), not when it exceeds it.
  bool reached = false;
  // The quantity, when not the cause's usual one (a string literal), e.g. "sample counter jump back"
  // for a stale-measurements trip that is not a run of bad samples.
  const char* what = nullptr;
  bool tripped() const noexcept { return cause != TripCause::kNone; }
};

const char* TripCauseName(TripCause c) noexcept;
// e.g. "overcurrent trip: phase b |i_inv| = 23.4 A > 21.2 A at sample 41230" (allocates).
std::string Describe(const TripInfo& t);

}  // namespace svoc::control
