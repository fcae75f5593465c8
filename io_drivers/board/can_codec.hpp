// CAN codec of the board protocol: payload structs <-> CAN / CAN FD frames (docs/BOARD_PROTOCOL.md
// section 3). Pure (no sockets), allocation-free, noexcept. One encoder per transmitting node (it owns
// the rolling counters), one decoder per receiving node (counter checks, classic measurement assembly,
// rejection statistics).
#pragma once

#include <array>
#include <cstdint>

#include "io_drivers/board/board_protocol.hpp"

namespace svoc::board {

// The socket-independent frame: the transport copies it to / from struct canfd_frame.
struct CanFrame {
  std::uint32_t id = 0;   // 11-bit SFF id
  std::uint8_t len = 0;   // payload bytes (0..8 classic; FD: 0..8,12,16,20,24,32,48,64)
  bool fd = false;        // CAN FD frame
  bool brs = false;       // bit-rate switch (FD only)
  std::array<std::uint8_t, 64> data{};
};

struct CanEncodeStats {
  std::uint64_t frames = 0;
  std::uint64_t saturated = 0;  // signal values clamped at a range limit
};

class CanEncoder {
 public:
  // Classic: writes 4 frames (MEAS_CURRENT, _VPCC, _VGRID, _STATUS); FD: 1 frame (MEAS_FD).
  // `out` must hold 4 frames. Returns the number written.
  int EncodeMeasurement(const MeasPayload& m, Variant v, CanFrame* out) noexcept;
  void EncodeCommand(const CommandPayload& c, Variant v, CanFrame* out) noexcept;
  void EncodeHeartbeat(const HeartbeatPayload& h, bool from_board, CanFrame* out) noexcept;
  void EncodeFault(const FaultPayload& f, CanFrame* out) noexcept;
  const CanEncodeStats& stats() const noexcept { return stats_; }

 private:
  std::uint8_t NextRc(std::uint32_t can_id) noexcept;
  std::array<std::uint8_t, 16> rc_{};
  CanEncodeStats stats_;
};

enum class DecodeResult : std::uint8_t {
  kOk = 0,        // a complete message is in *out
  kPartial,       // accepted part of a classic measurement group
  kUnknownId,
  kBadLength,     // wrong DLC, or a classic id sent as FD / an FD id as classic
  kRepeated,      // rolling counter equal to the last one
  kBadCounter,    // rolling counter older than the last one (out of order)
  kBadCrc,        // serial only
  kBadFraming,    // serial only (COBS error, too short / too long)
};

struct CanDecodeStats {
  std::uint64_t ok = 0;              // complete messages
  std::uint64_t unknown_id = 0;
  std::uint64_t bad_length = 0;
  std::uint64_t repeated = 0;
  std::uint64_t bad_counter = 0;
  std::uint64_t lost_frames = 0;     // gaps in the rolling counters
  std::uint64_t incomplete_groups = 0;  // classic measurement groups dropped incomplete
  std::uint64_t rejected() const noexcept { return unknown_id + bad_length + repeated + bad_counter; }
};

class CanDecoder {
 public:
  DecodeResult Decode(const CanFrame& f, Decoded* out) noexcept;
  const CanDecodeStats& stats() const noexcept { return stats_; }
  void Reset() noexcept { *this = CanDecoder{}; }

 private:
  std::array<CounterState, 16> rc_{};
  CanDecodeStats stats_;
  // Classic measurement assembly: bit k of parts_ = frame k of the group with tag group_tag_.
  MeasPayload group_{};
  std::uint8_t group_tag_ = 0;
  std::uint8_t parts_ = 0;
};

// Index 0..15 of an id's rolling-counter slot, -1 for an unknown id.
int CanSlot(std::uint32_t can_id) noexcept;

}  // namespace svoc::board
