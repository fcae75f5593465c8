// Serial codec of the board protocol (docs/BOARD_PROTOCOL.md section 4): COBS framing with a 0x00
// delimiter, CRC-16/CCITT-FALSE per frame, a rolling counter per message type. Pure (no file
// descriptors), allocation-free, noexcept; the decoder is a byte-at-a-time state machine that
// resynchronises on the next delimiter after garbage.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/can_codec.hpp"  // DecodeResult

namespace svoc::board {

// Message types (high nibble of the first byte; the low nibble is the rolling counter).
namespace stype {
inline constexpr std::uint8_t kMeas = 0x1;
inline constexpr std::uint8_t kCmdVref = 0x3;
inline constexpr std::uint8_t kCmdMod = 0x4;
inline constexpr std::uint8_t kCtrlHeartbeat = 0x5;
inline constexpr std::uint8_t kBoardHeartbeat = 0x6;
inline constexpr std::uint8_t kFault = 0x7;
}  // namespace stype

// Unencoded sizes (type byte + payload + CRC) and on-the-wire sizes (+ COBS code byte + 0x00).
inline constexpr std::size_t kSerialMeasRawBytes = 1 + 18 + 2;
inline constexpr std::size_t kSerialCmdRawBytes = 1 + 9 + 2;
inline constexpr std::size_t kSerialHeartbeatRawBytes = 1 + 7 + 2;
inline constexpr std::size_t kSerialFaultRawBytes = 1 + 7 + 2;
inline constexpr std::size_t kSerialMeasWireBytes = kSerialMeasRawBytes + 2;            // 23
inline constexpr std::size_t kSerialCmdWireBytes = kSerialCmdRawBytes + 2;              // 14
inline constexpr std::size_t kSerialHeartbeatWireBytes = kSerialHeartbeatRawBytes + 2;  // 12
inline constexpr std::size_t kSerialMaxWireBytes = 32;  // buffer size for one encoded frame

// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, not reflected, xorout 0 ("123456789" -> 0x29B1).
std::uint16_t Crc16CcittFalse(const std::uint8_t* data, std::size_t n) noexcept;

// COBS. Encode: out must hold n + n / 254 + 1 bytes; returns the encoded length (no delimiter).
std::size_t CobsEncode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) noexcept;
// Decode (input without the delimiter). Returns false on a malformed input or overflow of `cap`.
bool CobsDecode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap,
                std::size_t* out_len) noexcept;

struct SerialEncodeStats {
  std::uint64_t frames = 0;
  std::uint64_t saturated = 0;
};

class SerialEncoder {
 public:
  // Each writes one complete wire frame (COBS + 0x00) into out[kSerialMaxWireBytes]; returns its length.
  std::size_t EncodeMeasurement(const MeasPayload& m, std::uint8_t* out) noexcept;
  std::size_t EncodeCommand(const CommandPayload& c, std::uint8_t* out) noexcept;
  std::size_t EncodeHeartbeat(const HeartbeatPayload& h, bool from_board, std::uint8_t* out) noexcept;
  std::size_t EncodeFault(const FaultPayload& f, std::uint8_t* out) noexcept;
  const SerialEncodeStats& stats() const noexcept { return stats_; }

 private:
  std::size_t Finish(std::uint8_t* raw, std::size_t n, std::uint8_t* out) noexcept;
  std::uint8_t NextRc(std::uint8_t type) noexcept;
  std::array<std::uint8_t, 16> rc_{};
  SerialEncodeStats stats_;
};

struct SerialDecodeStats {
  std::uint64_t bytes = 0;
  std::uint64_t ok = 0;              // valid messages
  std::uint64_t crc_errors = 0;      // CRC-16 mismatch
  std::uint64_t framing_errors = 0;  // COBS error, frame too long
  std::uint64_t resyncs = 0;         // bytes thrown away up to the next delimiter (after any error)
  std::uint64_t bad_length = 0;      // CRC fine but the payload length is wrong for the type
  std::uint64_t unknown_type = 0;
  std::uint64_t repeated = 0;
  std::uint64_t bad_counter = 0;
  std::uint64_t lost_frames = 0;     // gaps in the rolling counters: frames dropped on the way
  std::uint64_t rejected() const noexcept {
    return crc_errors + framing_errors + bad_length + unknown_type + repeated + bad_counter;
  }
};

class SerialDecoder {
 public:
  // Feeds one received byte. kOk: *out holds a message. kPartial: nothing complete yet (also for
  // idle delimiters). Any other value: a frame ended at this byte and was rejected (counted).
  DecodeResult Push(std::uint8_t byte, Decoded* out) noexcept;
  const SerialDecodeStats& stats() const noexcept { return stats_; }

 private:
  DecodeResult Complete(Decoded* out) noexcept;
  std::array<std::uint8_t, kSerialMaxWireBytes> buf_{};
  std::size_t n_ = 0;
  bool overflow_ = false;
  std::array<CounterState, 16> rc_{};
  // Round-robin AUX telemetry: v_grid a, b, c and v_dc, held between refreshes.
  std::array<double, 4> aux_{};
  SerialDecodeStats stats_;
};

}  // namespace svoc::board
