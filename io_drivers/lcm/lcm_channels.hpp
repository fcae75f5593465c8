// LCM channel names and default URLs of the HIL (documented in docs/HIL.md).
// Two multicast buses keep the 20 kHz loop away from the telemetry: every LCM instance on a udpm
// group receives every packet of that group, so the plant and the controller's front end sit alone
// on the CONTROL bus, and telemetry / status / setpoints go on the OPS bus (lcm-logger, lcm-spy).
// ttl=0: multicast never leaves the host (scripts/netns.sh runs the processes in
// a network namespace with only loopback).
#pragma once

#include <string>

namespace svoc::io::lcm_channels {

inline constexpr const char* kDefaultControlUrl = "udpm://239.255.76.67:7667?ttl=0";
inline constexpr const char* kDefaultOpsUrl = "udpm://239.255.76.67:7668?ttl=0";

// control bus
inline constexpr const char* kMeasurement = "SVOC_MEAS";          // measurement_t, plant -> svoc-rt
inline constexpr const char* kCommand = "SVOC_CMD";               // command_t, svoc-rt -> plant
inline constexpr const char* kGridEvent = "SVOC_GRID_EVENT";      // grid_event_t, tool -> plant
inline constexpr const char* kGridEventAck = "SVOC_GRID_EVENT_ACK";  // grid_event_ack_t, plant -> tool
// ops bus
inline constexpr const char* kSetpoint = "SVOC_SETPOINT";         // setpoint_t, operator -> svoc-rt
inline constexpr const char* kSetpointAck = "SVOC_SETPOINT_ACK";  // setpoint_ack_t, svoc-rt -> operator
inline constexpr const char* kReset = "SVOC_RESET";               // reset_t, operator -> svoc-rt
inline constexpr const char* kResetAck = "SVOC_RESET_ACK";        // reset_ack_t, svoc-rt -> operator
inline constexpr const char* kTelemetry = "SVOC_TELEM";           // telemetry_t, decimated (lcm-spy)
inline constexpr const char* kTelemetryFull = "SVOC_TELEM_FULL";  // telemetry_batch_t: every sample, 20 per message (lcm-logger)
inline constexpr const char* kStatusRt = "SVOC_STATUS_RT";        // status_t of svoc-rt
inline constexpr const char* kStatusPlant = "SVOC_STATUS_PLANT";  // status_t of svoc-plant

// A microgrid run: one svoc-plant and N svoc-rt processes, inverter k (1..N) on its own channels:
// the per-inverter names above with the suffix "_k" (SVOC_MEAS_2, SVOC_CMD_2, SVOC_STATUS_RT_2,
// SVOC_TELEM_FULL_2, SVOC_SETPOINT_2 ...). With N = 1 (every single-inverter run) the names are the
// ones above, unchanged. SVOC_GRID_EVENT(_ACK) and SVOC_STATUS_PLANT belong to the one plant: no suffix;
// with N >= 2 the plant also sends its status to inverter k on SVOC_STATUS_PLANT_k, signed with
// inverter k's key (each inverter's channels have their own key: docs/HIL.md "Microgrid HIL").
inline constexpr int kMaxInverters = 4;

struct InverterChannels {
  std::string measurement = kMeasurement, command = kCommand;
  std::string setpoint = kSetpoint, setpoint_ack = kSetpointAck, reset = kReset, reset_ack = kResetAck;
  std::string telemetry = kTelemetry, telemetry_full = kTelemetryFull, status_rt = kStatusRt;
  std::string status_plant = kStatusPlant;  // the plant's status as this inverter's svoc-rt receives it
};

// inverter: 1..n_inverters (n_inverters 1..kMaxInverters).
inline InverterChannels ChannelsOf(int inverter, int n_inverters) {
  InverterChannels c;
  if (n_inverters <= 1) return c;
  const std::string s = "_" + std::to_string(inverter);
  for (std::string* n : {&c.measurement, &c.command, &c.setpoint, &c.setpoint_ack, &c.reset, &c.reset_ack, &c.telemetry,
                         &c.telemetry_full, &c.status_rt, &c.status_plant}) {
    *n += s;
  }
  return c;
}

}  // namespace svoc::io::lcm_channels
