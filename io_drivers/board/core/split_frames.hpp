// Protocol v2's split frames (docs/BOARD_PROTOCOL.md section 9): the host -> board split reference
// (SplitReference) and the board -> host split measurement (the board QSGs' phasors, V_dc, STATUS,
// the exchange sample k), as one classic-CAN group of 8-byte frames or one CAN FD frame, each
// protected end to end by an 8-bit rolling counter and a CRC-16/CCITT-FALSE over a data id (protocol
// version + CAN id) and every payload byte (AUTOSAR E2E profile 5 style). The same code runs on the
// board (cross-compiled for the Cortex-M4F) and on the host.
// Freestanding (README.md here): no heap, no exceptions, no OS; <stdint.h> only; float32.
#pragma once

#include <stdint.h>

#include "io_drivers/board/core/board_qsg.hpp"
#include "io_drivers/board/core/split_loop.hpp"

namespace svoc::board::core {

inline constexpr uint8_t kSplitProtocolVersion = 2;

// CAN ids (11 bit). The classic groups use consecutive ids, frame j of a group at base + j.
namespace split_id {
inline constexpr uint32_t kRefClassic0 = 0x140;   // SPLIT_REF_0 .. SPLIT_REF_4 (0x140 .. 0x144)
inline constexpr uint32_t kRefFd = 0x148;         // SPLIT_REF_FD
inline constexpr uint32_t kMeasClassic0 = 0x150;  // SPLIT_MEAS_0 .. SPLIT_MEAS_5 (0x150 .. 0x155)
inline constexpr uint32_t kMeasFd = 0x158;        // SPLIT_MEAS_FD
}  // namespace split_id

inline constexpr int kSplitRefFrames = 5;     // classic frames per reference
inline constexpr int kSplitMeasFrames = 6;    // classic frames per measurement
inline constexpr int kSplitClassicLen = 8;
inline constexpr int kSplitRefStreamLen = 40;   // 5 x 8: the classic group's bytes in a row
inline constexpr int kSplitMeasStreamLen = 48;  // 6 x 8
inline constexpr int kSplitFdLen = 48;          // both FD frames (the smallest FD length >= 40 / 48)
inline constexpr int kSplitMaxStreamLen = 48;

// Scalings (physical = raw x factor); encoders round to nearest and saturate (int16 -32768 never sent).
namespace split_scale {
inline constexpr float kVoltageV = 0.01f;   // V*, v_pcc, v_grid phasor re / im (int16)
inline constexpr float kCurrentA = 0.002f;  // A, i_inv phasor re / im (int16)
inline constexpr float kOmegaRadS = 0.01f;  // omega (uint16)
inline constexpr float kVdcV = 0.01f;       // V_dc (uint16)
inline constexpr float kScaleRaw = 255.0f;  // s = raw / 255 (uint8); the board uses kp_v_s = kp_v raw / 255
// The encoders' codes per unit (exact in float32, so raw = round(v x 100) has a single rounding).
inline constexpr float kPerVolt = 100.0f;   // 1 / 0.01 V (also V_dc)
inline constexpr float kPerAmp = 500.0f;    // 1 / 0.002 A
inline constexpr float kPerRadS = 100.0f;   // 1 / 0.01 rad/s
}  // namespace split_scale

// Byte offsets in a group's byte stream (the classic frames' payloads in a row; the FD frame's payload).
namespace split_layout {
// reference
inline constexpr int kRefN0 = 0, kRefOmega = 2, kRefS = 4 /* a, b, c */, kRefFlags = 7;
inline constexpr int kRefPhase = 8;  // + 8 p: V_RE, V_IM, A_RE, A_IM (int16)
inline constexpr int kRefCounter = 32, kRefCrc = 38;
// measurement
inline constexpr int kMeasK = 0, kMeasVdc = 4, kMeasStatus = 6;
inline constexpr int kMeasVpcc = 8, kMeasIinv = 20, kMeasVgrid = 32;  // + 4 p: RE, IM (int16)
inline constexpr int kMeasCounter = 44, kMeasCrc = 46;
inline constexpr uint8_t kFlagGateEnable = 0x01;
}  // namespace split_layout

enum class SplitVariant : uint8_t { kClassic = 0, kFd = 1 };

struct SplitFrame {
  uint32_t id = 0;
  uint8_t len = 0;
  bool fd = false;
  uint8_t data[64] = {};
};

// Board -> host, once per exchange: the board QSGs' phasors at the exchange sample k.
struct SplitMeasurement {
  uint32_t k = 0;
  Phasor v_pcc[3], i_inv[3], v_grid[3];
  float v_dc_v = 0.0f;
  uint16_t status = 0;
};

// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0), continued from crc.
uint16_t SplitCrc16(const uint8_t* p, int n, uint16_t crc = 0xFFFF) noexcept;
// The CRC of a group: over the data id (0x2000 | the CAN id of the group's first frame / the FD frame,
// little-endian) and every byte of the stream except the CRC field itself.
uint16_t SplitGroupCrc(uint32_t first_id, const uint8_t* stream, int len, int crc_offset) noexcept;

// Quantisers: raw = v x per_unit (split_scale::kPer*) rounded to nearest (half away from zero) and
// saturated (*saturated set when clamped or not finite; NaN gives 0). The decoder's values are, in
// float32: float(raw) * split_scale::kVoltageV / kCurrentA / kOmegaRadS / kVdcV, and
// kp_v_s = kp_v * float(raw_s) * (1.0f / 255.0f). A model of the wire that must match these bit for
// bit (the simulator's) calls these functions rather than re-deriving them in double.
int16_t SplitQuantI16(float v, float per_unit, bool* saturated) noexcept;
uint16_t SplitQuantU16(float v, float per_unit, bool* saturated) noexcept;
uint8_t SplitQuantScale(float s, bool* saturated) noexcept;

// n0 widened against the board's sample counter: the sample nearest to now whose low 16 bits are low16.
uint64_t WidenSample16(uint64_t now, uint16_t low16) noexcept;
// k widened against the host's last 64-bit sample: the nearest with these low 32 bits.
uint64_t WidenSample32(uint64_t last, uint32_t low32) noexcept;

class SplitEncoder {
 public:
  // Frames of one reference (5 classic, or 1 FD) into out[]; returns their number. s = kp_v_s / kp_v
  // (the limiter scale, 0..1) with kp_v the host's gain (the board multiplies by its own kp_v).
  int EncodeReference(const SplitReference& r, float kp_v, SplitVariant v, SplitFrame* out) noexcept;
  // Frames of one measurement (6 classic, or 1 FD) into out[]; returns their number.
  int EncodeMeasurement(const SplitMeasurement& m, SplitVariant v, SplitFrame* out) noexcept;
  uint32_t saturated() const noexcept { return saturated_; }  // fields clamped (or not finite)

 private:
  uint8_t ref_counter_ = 0, meas_counter_ = 0;
  uint32_t saturated_ = 0;
};

enum class SplitRx : uint8_t {
  kIgnored,      // not a split frame id (v1 frames, heartbeats: other decoders' business)
  kPending,      // a classic frame accepted into the group being assembled
  kReference,    // a reference completed and checked: reference()
  kMeasurement,  // a measurement completed and checked: measurement()
  kBadLength,    // wrong length or FD flag for the id
  kOutOfGroup,   // a classic frame that does not continue the group in progress (or its start was lost)
  kCrc,          // CRC mismatch: corrupted, a group mixed from two exchanges, or another message's payload
  kRepeated,     // counter delta 0: a repeated (stale) group
  kBadCounter,   // counter delta > kMaxCounterDelta: old / out of order
};

struct SplitRxCounters {
  uint32_t references = 0, measurements = 0;
  uint32_t bad_length = 0, out_of_group = 0, crc = 0, repeated = 0, bad_counter = 0;
  uint32_t incomplete_groups = 0;  // classic groups dropped before they were complete (not a frame count)
  uint32_t lost = 0;               // groups missing by the counter (delta - 1 per accepted one)
  uint32_t rejected() const noexcept { return bad_length + out_of_group + crc + repeated + bad_counter; }
};

// Counter acceptance (per message): delta = (c - last) mod 256; 0 repeated; 1..kMaxCounterDelta
// accepted (delta - 1 lost); otherwise rejected, but the counter after a rejected one is accepted
// (a restarted sender costs one group). The first group is always accepted.
inline constexpr uint8_t kMaxCounterDelta = 15;

class SplitDecoder {
 public:
  // kp_v: the board's own proportional voltage gain (the reference's kp_v_s = kp_v s).
  constexpr explicit SplitDecoder(float kp_v = 0.0f) noexcept : kp_v_(kp_v) {}
  // One received frame; now = the receiver's sample counter (the board widens n0 against it).
  SplitRx OnFrame(const SplitFrame& f, uint64_t now = 0) noexcept;
  const SplitReference& reference() const noexcept { return ref_; }
  const SplitMeasurement& measurement() const noexcept { return meas_; }
  uint8_t reference_scale_raw(int x) const noexcept { return s_raw_[x]; }
  const SplitRxCounters& counters() const noexcept { return c_; }

 private:
  struct Assembly {
    uint8_t buf[kSplitMaxStreamLen] = {};
    int next = 0;                 // the classic frame index expected next (0: none in progress)
    bool have = false, have_rejected = false;
    uint8_t last = 0, last_rejected = 0;
  };
  SplitRx OnClassic(const SplitFrame& f, bool ref, int index, uint64_t now) noexcept;
  SplitRx Complete(bool ref, const uint8_t* stream, uint32_t first_id, uint64_t now) noexcept;
  SplitRx CheckCounter(Assembly& a, uint8_t c) noexcept;
  void ParseReference(const uint8_t* s, uint64_t now) noexcept;
  void ParseMeasurement(const uint8_t* s) noexcept;

  float kp_v_;
  Assembly ref_asm_, meas_asm_;
  SplitReference ref_{};
  SplitMeasurement meas_{};
  uint8_t s_raw_[3] = {0, 0, 0};
  SplitRxCounters c_{};
};

}  // namespace svoc::board::core
