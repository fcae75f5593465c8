// The gate-driver board protocol (docs/BOARD_PROTOCOL.md): ids, scaling, flags and the payload
// structs in physical units. Pure: no sockets, no allocation. Shared by the controller's front ends
// (io_drivers/can, io_drivers/serial) and the board emulator.
#pragma once

#include <array>
#include <cstdint>

#include "io_drivers/sample_values.hpp"

namespace svoc::board {

inline constexpr std::uint8_t kProtocolVersion = 1;

// 11-bit CAN identifiers (lower wins arbitration).
namespace id {
inline constexpr std::uint32_t kBoardFault = 0x080;
inline constexpr std::uint32_t kCtrlHeartbeat = 0x090;
inline constexpr std::uint32_t kBoardHeartbeat = 0x091;
inline constexpr std::uint32_t kCmdVref = 0x100;
inline constexpr std::uint32_t kCmdMod = 0x101;
inline constexpr std::uint32_t kCmdVrefFd = 0x102;
inline constexpr std::uint32_t kCmdModFd = 0x103;
inline constexpr std::uint32_t kMeasCurrent = 0x110;
inline constexpr std::uint32_t kMeasVpcc = 0x111;
inline constexpr std::uint32_t kMeasVgrid = 0x112;
inline constexpr std::uint32_t kMeasStatus = 0x113;
inline constexpr std::uint32_t kMeasFd = 0x120;
}  // namespace id

inline constexpr std::uint8_t kClassicLen = 8;
inline constexpr std::uint8_t kCmdFdLen = 12;
inline constexpr std::uint8_t kMeasFdLen = 32;

// STATUS bits (16 bits on the wire).
namespace status {
inline constexpr std::uint16_t kGatesEnabled = 1u << 0;
inline constexpr std::uint16_t kTripOcA = 1u << 1;
inline constexpr std::uint16_t kTripOcB = 1u << 2;
inline constexpr std::uint16_t kTripOcC = 1u << 3;
inline constexpr std::uint16_t kTripDcOv = 1u << 4;
inline constexpr std::uint16_t kTripDcUv = 1u << 5;
inline constexpr std::uint16_t kTripCmdTimeout = 1u << 6;
inline constexpr std::uint16_t kTripHbTimeout = 1u << 7;
inline constexpr std::uint16_t kCmdMissed = 1u << 8;
inline constexpr std::uint16_t kCmdRejected = 1u << 9;
inline constexpr std::uint16_t kRefSaturated = 1u << 10;
inline constexpr std::uint16_t kTripGateDriver = 1u << 11;
inline constexpr std::uint16_t kTripOvertemp = 1u << 12;
inline constexpr std::uint16_t kTripLatched = 1u << 13;
inline constexpr std::uint16_t kDefinedMask = 0x3FFF;
}  // namespace status

enum class FaultCode : std::uint8_t {
  kNone = 0,
  kOvercurrent = 1,
  kDcOvervoltage = 2,
  kDcUndervoltage = 3,
  kCmdTimeout = 4,
  kHbTimeout = 5,
  kGateDriver = 6,
  kOvertemp = 7,
  kProtocol = 8,
};

enum class NodeState : std::uint8_t { kInit = 0, kStandby = 1, kRunning = 2, kFault = 3 };

// Scaling: physical = raw * factor. int16 ranges are symmetric (+-32767), -32768 is never sent.
namespace scale {
inline constexpr double kCurrentA = 0.002;   // I_INV_*   int16  +-65.534 A
inline constexpr double kVoltageV = 0.01;    // V_PCC_*, V_GRID_*, V_REF_*  int16  +-327.67 V
inline constexpr double kVdcV = 0.01;        // V_DC      uint16 0..655.35 V
inline constexpr double kModulation = 1e-4;  // M_*       int16  +-1.0 (raw +-10000)
inline constexpr std::int32_t kModulationRawMax = 10000;
}  // namespace scale

// Board defaults (section 5 of the spec).
inline constexpr int kCmdMissLimit = 3;             // N_miss consecutive exchanges -> gates off
inline constexpr double kHeartbeatPeriodS = 0.010;  // both directions
inline constexpr double kHeartbeatTimeoutS = 0.050; // T_hb
inline constexpr double kTripCurrentA = 30.0;       // I_trip

enum class RefMode : std::uint8_t { kVoltage = 0, kModulation = 1 };
enum class Variant : std::uint8_t { kClassic = 0, kFd = 1 };

// Board -> controller, one per exchange.
struct MeasPayload : SampleValues {  // i_inv_a, v_pcc_v, v_grid_v, v_dc_v
  std::uint32_t sample = 0;      // board sample counter, low `sample_bits` bits valid
  std::uint8_t sample_bits = 32; // 32 (FD), 24 (classic), 16 (serial)
  std::uint16_t status = 0;
};

// Controller -> board, one per exchange.
struct CommandPayload {
  std::uint32_t sample = 0;       // the measurement sample answered, low `sample_bits` valid
  std::uint8_t sample_bits = 32;  // 32 (FD), 8 (classic), 16 (serial)
  RefMode mode = RefMode::kVoltage;
  std::array<double, 3> ref{};    // V (kVoltage) or modulation index (kModulation)
  bool gate_enable = false;
};

// Protocol v2's link mode in the CAN heartbeat (byte 7 bits 4-7, reserved = 0 in v1; section 9.4).
enum class LinkMode : std::uint8_t { kPerSample = 0, kSplitClassic = 1, kSplitFd = 2 };
inline constexpr std::uint8_t kProtocolVersionSplit = 2;

struct HeartbeatPayload {
  NodeState state = NodeState::kInit;
  std::uint8_t proto_version = kProtocolVersion;
  std::uint32_t uptime_ms = 0;
  std::uint8_t rx_errors = 0;  // saturating
  LinkMode link_mode = LinkMode::kPerSample;  // CAN only (the serial heartbeat has no room for it)
};

struct FaultPayload {
  FaultCode code = FaultCode::kNone;
  std::uint16_t status = 0;
  std::uint32_t sample = 0;
};

enum class MsgKind : std::uint8_t {
  kNone = 0,  // nothing complete yet (a partial classic measurement) or rejected
  kMeasurement,
  kCommand,
  kCtrlHeartbeat,
  kBoardHeartbeat,
  kFault,
};

struct Decoded {
  MsgKind kind = MsgKind::kNone;
  MeasPayload meas;
  CommandPayload cmd;
  HeartbeatPayload hb;
  FaultPayload fault;
};

// Widens a counter of which only the low `bits` bits are known to the 64-bit value nearest to
// `last` (ties go forward). For the sample counter of the classic (24 bit) and serial (16 bit) links.
constexpr std::uint64_t ExtendCounter(std::uint64_t last, std::uint32_t raw, int bits) noexcept {
  if (bits <= 0 || bits >= 64) return raw;
  const std::uint64_t mod = std::uint64_t{1} << bits;
  const std::uint64_t mask = mod - 1;
  std::uint64_t cand = (last & ~mask) | (raw & mask);
  if (cand + mod / 2 <= last) {
    cand += mod;  // wrapped forward
  } else if (cand > last + mod / 2 && cand >= mod) {
    cand -= mod;  // an older value just before the wrap
  }
  return cand;
}

// Rolling 4-bit counter check (spec section 5): delta 0 repeated, 1..7 accepted (delta-1 lost),
// 8..15 old / out of order. The first frame is always accepted; after a rejection, a frame that
// follows the rejected one in sequence is accepted (resynchronisation after a sender restart or a
// long loss costs one frame).
enum class CounterVerdict : std::uint8_t { kOk, kRepeated, kOld };
struct CounterState {
  bool seen = false;
  bool has_rejected = false;
  std::uint8_t last = 0;
  std::uint8_t rejected = 0;
  // Returns the verdict; on kOk adds the number of lost frames (when known) to *lost.
  CounterVerdict Check(std::uint8_t rc, std::uint64_t* lost) noexcept {
    rc &= 0x0F;
    if (!seen || (has_rejected && rc == ((rejected + 1) & 0x0F))) {
      seen = true;
      has_rejected = false;
      last = rc;
      return CounterVerdict::kOk;
    }
    const std::uint8_t delta = static_cast<std::uint8_t>((rc - last) & 0x0F);
    if (delta == 0 || delta >= 8) {
      has_rejected = true;
      rejected = rc;
      return delta == 0 ? CounterVerdict::kRepeated : CounterVerdict::kOld;
    }
    *lost += delta - 1u;
    last = rc;
    has_rejected = false;
    return CounterVerdict::kOk;
  }
};

// Fixed-point helpers with saturation; *saturated is incremented when the value was clamped.
std::int16_t ToInt16(double value, double factor, std::int32_t raw_max, std::uint64_t* saturated) noexcept;
std::uint16_t ToUint16(double value, double factor, std::uint64_t* saturated) noexcept;

}  // namespace svoc::board
