#include "io_drivers/board/core/split_frames.hpp"

namespace svoc::board::core {

namespace {

namespace L = split_layout;
namespace S = split_scale;

struct CrcTable {
  uint16_t t[256];
};
constexpr CrcTable MakeCrcTable() noexcept {
  CrcTable tab{};
  for (int b = 0; b < 256; ++b) {
    uint16_t c = static_cast<uint16_t>(b << 8);
    for (int k = 0; k < 8; ++k) c = static_cast<uint16_t>((c & 0x8000u) ? (c << 1) ^ 0x1021u : c << 1);
    tab.t[b] = c;
  }
  return tab;
}
constexpr CrcTable kCrc = MakeCrcTable();

inline void Put16(uint8_t* p, uint16_t v) noexcept {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void Put32(uint8_t* p, uint32_t v) noexcept {
  for (int k = 0; k < 4; ++k) p[k] = static_cast<uint8_t>(v >> (8 * k));
}
inline uint16_t Get16(const uint8_t* p) noexcept { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
inline int16_t GetI16(const uint8_t* p) noexcept { return static_cast<int16_t>(Get16(p)); }
inline uint32_t Get32(const uint8_t* p) noexcept {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
inline void Copy(uint8_t* d, const uint8_t* s, int n) noexcept {
  for (int k = 0; k < n; ++k) d[k] = s[k];
}

// Round to nearest (half away from zero) of x in [lo, hi]; clamped (and NaN -> 0) with *sat set.
inline int32_t RoundClamp(float x, float lo, float hi, bool* sat) noexcept {
  if (!(x == x)) {  // NaN
    *sat = true;
    return 0;
  }
  if (x >= hi) {
    *sat = *sat || x > hi;
    return static_cast<int32_t>(hi);
  }
  if (x <= lo) {
    *sat = *sat || x < lo;
    return static_cast<int32_t>(lo);
  }
  return static_cast<int32_t>(x >= 0.0f ? x + 0.5f : x - 0.5f);
}

// Splits a stream into classic frames (ids first_id + j) or puts it in one FD frame. Only the frame's
// len bytes are written (the rest of data[] is not part of the frame).
int Emit(const uint8_t* stream, int stream_len, uint32_t classic0, uint32_t fd_id, SplitVariant v,
         SplitFrame* out) noexcept {
  if (v == SplitVariant::kFd) {
    out[0].id = fd_id;
    out[0].fd = true;
    out[0].len = static_cast<uint8_t>(kSplitFdLen);
    Copy(out[0].data, stream, kSplitFdLen);
    return 1;
  }
  const int n = stream_len / kSplitClassicLen;
  for (int j = 0; j < n; ++j) {
    out[j].id = classic0 + static_cast<uint32_t>(j);
    out[j].fd = false;
    out[j].len = static_cast<uint8_t>(kSplitClassicLen);
    Copy(out[j].data, stream + kSplitClassicLen * j, kSplitClassicLen);
  }
  return n;
}

}  // namespace

uint16_t SplitCrc16(const uint8_t* p, int n, uint16_t crc) noexcept {
  uint32_t c = crc;  // 32-bit arithmetic, truncated once (no per-byte masking of a uint16_t)
  for (int k = 0; k < n; ++k) c = (c << 8) ^ kCrc.t[((c >> 8) ^ p[k]) & 0xFFu];
  return static_cast<uint16_t>(c);
}

uint16_t SplitGroupCrc(uint32_t first_id, const uint8_t* stream, int len, int crc_offset) noexcept {
  const uint16_t data_id = static_cast<uint16_t>(0x2000u | (first_id & 0x7FFu));
  const uint8_t id_bytes[2] = {static_cast<uint8_t>(data_id), static_cast<uint8_t>(data_id >> 8)};
  uint16_t crc = SplitCrc16(id_bytes, 2);
  crc = SplitCrc16(stream, crc_offset, crc);
  return SplitCrc16(stream + crc_offset + 2, len - crc_offset - 2, crc);
}

int16_t SplitQuantI16(float v, float per_unit, bool* saturated) noexcept {
  return static_cast<int16_t>(RoundClamp(v * per_unit, -32767.0f, 32767.0f, saturated));
}
uint16_t SplitQuantU16(float v, float per_unit, bool* saturated) noexcept {
  return static_cast<uint16_t>(RoundClamp(v * per_unit, 0.0f, 65535.0f, saturated));
}
uint8_t SplitQuantScale(float s, bool* saturated) noexcept {
  return static_cast<uint8_t>(RoundClamp(s * S::kScaleRaw, 0.0f, 255.0f, saturated));
}

uint64_t WidenSample16(uint64_t now, uint16_t low16) noexcept {
  int32_t d = static_cast<int16_t>(static_cast<uint16_t>(low16 - static_cast<uint16_t>(now)));
  if (d < 0 && static_cast<uint64_t>(-d) > now) d += 65536;
  return d < 0 ? now - static_cast<uint64_t>(-d) : now + static_cast<uint64_t>(d);
}

uint64_t WidenSample32(uint64_t last, uint32_t low32) noexcept {
  const int64_t d = static_cast<int32_t>(low32 - static_cast<uint32_t>(last));
  if (d < 0 && static_cast<uint64_t>(-d) > last) return last + static_cast<uint64_t>(d + 4294967296LL);
  return d < 0 ? last - static_cast<uint64_t>(-d) : last + static_cast<uint64_t>(d);
}

int SplitEncoder::EncodeReference(const SplitReference& r, float kp_v, SplitVariant v, SplitFrame* out) noexcept {
  uint8_t s[kSplitMaxStreamLen];  // every byte written below (reserved ones 0)
  for (int k = L::kRefCounter + 1; k < L::kRefCrc; ++k) s[k] = 0;
  for (int k = kSplitRefStreamLen; k < kSplitMaxStreamLen; ++k) s[k] = 0;
  bool sat = false;
  Put16(s + L::kRefN0, static_cast<uint16_t>(r.valid_from));
  Put16(s + L::kRefOmega, SplitQuantU16(r.omega_rad_s, S::kPerRadS, &sat));
  for (int x = 0; x < 3; ++x) {
    const PhaseReference& p = r.ph[x];
    const float scale = kp_v > 0.0f ? p.kp_v_s / kp_v : 0.0f;
    if (!(kp_v > 0.0f) && p.kp_v_s != 0.0f) sat = true;  // no gain to scale by
    s[L::kRefS + x] = SplitQuantScale(scale, &sat);
    uint8_t* q = s + L::kRefPhase + 8 * x;
    Put16(q + 0, static_cast<uint16_t>(SplitQuantI16(p.v_re, S::kPerVolt, &sat)));
    Put16(q + 2, static_cast<uint16_t>(SplitQuantI16(p.v_im, S::kPerVolt, &sat)));
    Put16(q + 4, static_cast<uint16_t>(SplitQuantI16(p.a_re, S::kPerAmp, &sat)));
    Put16(q + 6, static_cast<uint16_t>(SplitQuantI16(p.a_im, S::kPerAmp, &sat)));
  }
  s[L::kRefFlags] = r.gate_enable ? L::kFlagGateEnable : 0;
  s[L::kRefCounter] = ref_counter_++;
  const int len = v == SplitVariant::kFd ? kSplitFdLen : kSplitRefStreamLen;
  const uint32_t first = v == SplitVariant::kFd ? split_id::kRefFd : split_id::kRefClassic0;
  Put16(s + L::kRefCrc, SplitGroupCrc(first, s, len, L::kRefCrc));
  if (sat) ++saturated_;
  return Emit(s, kSplitRefStreamLen, split_id::kRefClassic0, split_id::kRefFd, v, out);
}

int SplitEncoder::EncodeMeasurement(const SplitMeasurement& m, SplitVariant v, SplitFrame* out) noexcept {
  uint8_t s[kSplitMaxStreamLen];  // every byte written below (reserved ones 0)
  s[L::kMeasCounter + 1] = 0;
  bool sat = false;
  Put32(s + L::kMeasK, m.k);
  Put16(s + L::kMeasVdc, SplitQuantU16(m.v_dc_v, S::kPerVolt, &sat));
  Put16(s + L::kMeasStatus, m.status);
  const struct {
    const Phasor* ph;
    int offset;
    float per_unit;
  } sig[3] = {{m.v_pcc, L::kMeasVpcc, S::kPerVolt}, {m.i_inv, L::kMeasIinv, S::kPerAmp},
              {m.v_grid, L::kMeasVgrid, S::kPerVolt}};
  for (const auto& g : sig) {
    for (int x = 0; x < 3; ++x) {
      Put16(s + g.offset + 4 * x, static_cast<uint16_t>(SplitQuantI16(g.ph[x].re, g.per_unit, &sat)));
      Put16(s + g.offset + 4 * x + 2, static_cast<uint16_t>(SplitQuantI16(g.ph[x].im, g.per_unit, &sat)));
    }
  }
  s[L::kMeasCounter] = meas_counter_++;
  const uint32_t first = v == SplitVariant::kFd ? split_id::kMeasFd : split_id::kMeasClassic0;
  Put16(s + L::kMeasCrc, SplitGroupCrc(first, s, kSplitMeasStreamLen, L::kMeasCrc));
  if (sat) ++saturated_;
  return Emit(s, kSplitMeasStreamLen, split_id::kMeasClassic0, split_id::kMeasFd, v, out);
}

SplitRx SplitDecoder::OnFrame(const SplitFrame& f, uint64_t now) noexcept {
  const uint32_t id = f.id;
  const bool ref_classic = id >= split_id::kRefClassic0 && id < split_id::kRefClassic0 + kSplitRefFrames;
  const bool meas_classic = id >= split_id::kMeasClassic0 && id < split_id::kMeasClassic0 + kSplitMeasFrames;
  if (ref_classic || meas_classic) {
    if (f.fd || f.len != kSplitClassicLen) {
      ++c_.bad_length;
      return SplitRx::kBadLength;
    }
    const int index = static_cast<int>(id - (ref_classic ? split_id::kRefClassic0 : split_id::kMeasClassic0));
    return OnClassic(f, ref_classic, index, now);
  }
  if (id != split_id::kRefFd && id != split_id::kMeasFd) return SplitRx::kIgnored;
  if (!f.fd || f.len != kSplitFdLen) {
    ++c_.bad_length;
    return SplitRx::kBadLength;
  }
  return Complete(id == split_id::kRefFd, f.data, id, now);
}

SplitRx SplitDecoder::OnClassic(const SplitFrame& f, bool ref, int index, uint64_t now) noexcept {
  Assembly& a = ref ? ref_asm_ : meas_asm_;
  const int frames = ref ? kSplitRefFrames : kSplitMeasFrames;
  if (index != a.next) {
    if (a.next != 0) ++c_.incomplete_groups;  // the group in progress is dropped
    a.next = 0;
    if (index != 0) {
      ++c_.out_of_group;
      return SplitRx::kOutOfGroup;
    }
  }
  Copy(a.buf + kSplitClassicLen * index, f.data, kSplitClassicLen);
  if (++a.next < frames) return SplitRx::kPending;
  a.next = 0;
  return Complete(ref, a.buf, ref ? split_id::kRefClassic0 : split_id::kMeasClassic0, now);
}

SplitRx SplitDecoder::CheckCounter(Assembly& a, uint8_t c) noexcept {
  if (a.have) {
    const uint8_t delta = static_cast<uint8_t>(c - a.last);
    if (delta == 0) {
      ++c_.repeated;
      return SplitRx::kRepeated;
    }
    const bool resync = a.have_rejected && c == static_cast<uint8_t>(a.last_rejected + 1);
    if (delta > kMaxCounterDelta && !resync) {
      a.have_rejected = true;
      a.last_rejected = c;
      ++c_.bad_counter;
      return SplitRx::kBadCounter;
    }
    if (!resync) c_.lost += delta - 1u;
  }
  a.have = true;
  a.have_rejected = false;
  a.last = c;
  return SplitRx::kPending;
}

SplitRx SplitDecoder::Complete(bool ref, const uint8_t* s, uint32_t first_id, uint64_t now) noexcept {
  const bool fd = first_id == split_id::kRefFd || first_id == split_id::kMeasFd;
  const int len = fd ? kSplitFdLen : (ref ? kSplitRefStreamLen : kSplitMeasStreamLen);
  const int crc_at = ref ? L::kRefCrc : L::kMeasCrc;
  if (SplitGroupCrc(first_id, s, len, crc_at) != Get16(s + crc_at)) {
    ++c_.crc;
    return SplitRx::kCrc;
  }
  const SplitRx rc = CheckCounter(ref ? ref_asm_ : meas_asm_, s[ref ? L::kRefCounter : L::kMeasCounter]);
  if (rc != SplitRx::kPending) return rc;
  if (ref) {
    ParseReference(s, now);
    ++c_.references;
    return SplitRx::kReference;
  }
  ParseMeasurement(s);
  ++c_.measurements;
  return SplitRx::kMeasurement;
}

void SplitDecoder::ParseReference(const uint8_t* s, uint64_t now) noexcept {
  ref_.valid_from = WidenSample16(now, Get16(s + L::kRefN0));
  ref_.omega_rad_s = static_cast<float>(Get16(s + L::kRefOmega)) * S::kOmegaRadS;
  for (int x = 0; x < 3; ++x) {
    const uint8_t* q = s + L::kRefPhase + 8 * x;
    PhaseReference& p = ref_.ph[x];
    p.v_re = static_cast<float>(GetI16(q + 0)) * S::kVoltageV;
    p.v_im = static_cast<float>(GetI16(q + 2)) * S::kVoltageV;
    p.a_re = static_cast<float>(GetI16(q + 4)) * S::kCurrentA;
    p.a_im = static_cast<float>(GetI16(q + 6)) * S::kCurrentA;
    s_raw_[x] = s[L::kRefS + x];
    p.kp_v_s = kp_v_ * static_cast<float>(s_raw_[x]) * (1.0f / S::kScaleRaw);
  }
  ref_.gate_enable = (s[L::kRefFlags] & L::kFlagGateEnable) != 0;
}

void SplitDecoder::ParseMeasurement(const uint8_t* s) noexcept {
  meas_.k = Get32(s + L::kMeasK);
  meas_.v_dc_v = static_cast<float>(Get16(s + L::kMeasVdc)) * S::kVdcV;
  meas_.status = Get16(s + L::kMeasStatus);
  Phasor* const dst[3] = {meas_.v_pcc, meas_.i_inv, meas_.v_grid};
  const int off[3] = {L::kMeasVpcc, L::kMeasIinv, L::kMeasVgrid};
  const float lsb[3] = {S::kVoltageV, S::kCurrentA, S::kVoltageV};
  for (int g = 0; g < 3; ++g) {
    for (int x = 0; x < 3; ++x) {
      dst[g][x].re = static_cast<float>(GetI16(s + off[g] + 4 * x)) * lsb[g];
      dst[g][x].im = static_cast<float>(GetI16(s + off[g] + 4 * x + 2)) * lsb[g];
    }
  }
}

}  // namespace svoc::board::core
