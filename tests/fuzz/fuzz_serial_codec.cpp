// Fuzzes the serial board-protocol decoder (io_drivers/board/serial_codec.*): the input is the raw
// byte stream of the link, fed byte by byte to one SerialDecoder; then COBS on its own.
// Invariants:
//  - per byte: bytes +1; kPartial changes no other counter; kOk: ok +1; any other result: exactly one
//    rejection counter +1, rejected() +1, resyncs +1, nothing decoded;
//  - decoded values are finite and inside the int16 / uint16 scaling range (docs/BOARD_PROTOCOL.md);
//  - round trip: an accepted message re-encoded (SerialEncoder) and decoded by a fresh decoder is the
//    same message (unless the encoder saturated: then the second round trip is stable);
//  - resynchronisation: after any garbage, a delimiter followed by a valid frame is never a framing or
//    CRC error (the counter check may still reject it);
//  - COBS: decode(encode(x)) == x for the input taken as a payload; CobsDecode never writes past cap.
#include <array>
#include <vector>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/serial_codec.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc::board;
using svoc::fuzz::InRange;

namespace {

void CheckTriple(const std::array<double, 3>& v, double factor, const char* what) {
  for (double x : v) FUZZ_CHECK(InRange(x, -32768 * factor, 32767 * factor), "%s = %g", what, x);
}

// Feeds a whole wire frame to a fresh decoder; returns the message it completes.
Decoded DecodeFresh(const std::uint8_t* w, std::size_t n) {
  SerialDecoder d;
  Decoded out;
  for (std::size_t i = 0; i < n; ++i) {
    const DecodeResult r = d.Push(w[i], &out);
    FUZZ_CHECK(r == (i + 1 == n ? DecodeResult::kOk : DecodeResult::kPartial), "re-decode byte %zu: result %d", i,
               static_cast<int>(r));
  }
  return out;
}

bool SameCmd(const CommandPayload& a, const CommandPayload& b) {
  return a.mode == b.mode && a.ref == b.ref && a.gate_enable == b.gate_enable && a.sample == b.sample &&
         a.sample_bits == b.sample_bits;
}

void RoundTrip(const Decoded& out) {
  SerialEncoder enc;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  switch (out.kind) {
    case MsgKind::kMeasurement: {
      const MeasPayload& m = out.meas;
      const std::size_t n = enc.EncodeMeasurement(m, w.data());
      FUZZ_CHECK(n <= kSerialMaxWireBytes, "wire length %zu", n);
      const Decoded a = DecodeFresh(w.data(), n);
      if (enc.stats().saturated == 0) {
        FUZZ_CHECK(a.meas.i_inv_a == m.i_inv_a && a.meas.v_pcc_v == m.v_pcc_v && a.meas.status == m.status &&
                       a.meas.sample == m.sample && a.meas.sample_bits == 16,
                   "measurement round trip differs");
        const unsigned slot = m.sample % 4;  // the round-robin value this frame carried
        FUZZ_CHECK(slot == 0 ? a.meas.v_dc_v == m.v_dc_v : a.meas.v_grid_v[slot - 1] == m.v_grid_v[slot - 1],
                   "round-robin value differs (slot %u)", slot);
      }
      break;
    }
    case MsgKind::kCommand: {
      const std::size_t n = enc.EncodeCommand(out.cmd, w.data());
      const Decoded a = DecodeFresh(w.data(), n);
      if (enc.stats().saturated == 0) {
        FUZZ_CHECK(SameCmd(a.cmd, out.cmd), "command round trip differs");
      } else {
        SerialEncoder enc2;
        const std::size_t n2 = enc2.EncodeCommand(a.cmd, w.data());
        FUZZ_CHECK(SameCmd(DecodeFresh(w.data(), n2).cmd, a.cmd), "command round trip not stable");
      }
      break;
    }
    case MsgKind::kCtrlHeartbeat:
    case MsgKind::kBoardHeartbeat: {
      const std::size_t n = enc.EncodeHeartbeat(out.hb, out.kind == MsgKind::kBoardHeartbeat, w.data());
      const Decoded a = DecodeFresh(w.data(), n);
      FUZZ_CHECK(a.kind == out.kind && a.hb.state == out.hb.state && a.hb.proto_version == out.hb.proto_version &&
                     a.hb.uptime_ms == out.hb.uptime_ms && a.hb.rx_errors == out.hb.rx_errors,
                 "heartbeat round trip differs");
      break;
    }
    case MsgKind::kFault: {
      const std::size_t n = enc.EncodeFault(out.fault, w.data());
      const Decoded a = DecodeFresh(w.data(), n);
      FUZZ_CHECK(a.fault.code == out.fault.code && a.fault.status == out.fault.status &&
                     a.fault.sample == out.fault.sample,
                 "fault round trip differs");
      break;
    }
    case MsgKind::kNone: FUZZ_CHECK(false, "kOk with kind none");
  }
}

DecodeResult PushChecked(SerialDecoder& dec, std::uint8_t byte, Decoded* out) {
  const SerialDecodeStats b = dec.stats();
  out->kind = MsgKind::kFault;  // must be reset by Push
  const DecodeResult r = dec.Push(byte, out);
  const SerialDecodeStats& a = dec.stats();
  FUZZ_CHECK(a.bytes == b.bytes + 1, "bytes not counted");
  FUZZ_CHECK(a.lost_frames >= b.lost_frames, "lost_frames went backwards");
  switch (r) {
    case DecodeResult::kPartial:
      FUZZ_CHECK(a.ok == b.ok && a.rejected() == b.rejected() && a.resyncs == b.resyncs && out->kind == MsgKind::kNone,
                 "kPartial changed counters");
      return r;
    case DecodeResult::kOk:
      FUZZ_CHECK(byte == 0 && a.ok == b.ok + 1 && a.rejected() == b.rejected() && out->kind != MsgKind::kNone,
                 "kOk not counted");
      return r;
    default: break;
  }
  FUZZ_CHECK(byte == 0, "a frame ended on a non-delimiter byte");
  FUZZ_CHECK(a.rejected() == b.rejected() + 1 && a.resyncs == b.resyncs + 1 && a.ok == b.ok, "rejection %d: counted %llu",
             static_cast<int>(r), static_cast<unsigned long long>(a.rejected() - b.rejected()));
  FUZZ_CHECK(out->kind == MsgKind::kNone && a.lost_frames == b.lost_frames, "a rejected frame decoded something");
  switch (r) {
    case DecodeResult::kBadFraming: FUZZ_CHECK(a.framing_errors == b.framing_errors + 1, "framing"); break;
    case DecodeResult::kBadCrc: FUZZ_CHECK(a.crc_errors == b.crc_errors + 1, "crc"); break;
    case DecodeResult::kBadLength: FUZZ_CHECK(a.bad_length == b.bad_length + 1, "length"); break;
    case DecodeResult::kUnknownId: FUZZ_CHECK(a.unknown_type == b.unknown_type + 1, "type"); break;
    case DecodeResult::kRepeated: FUZZ_CHECK(a.repeated == b.repeated + 1, "repeated"); break;
    case DecodeResult::kBadCounter: FUZZ_CHECK(a.bad_counter == b.bad_counter + 1, "counter"); break;
    default: FUZZ_CHECK(false, "result %d", static_cast<int>(r));
  }
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  SerialDecoder dec;
  Decoded out;
  for (std::size_t i = 0; i < size; ++i) {
    if (PushChecked(dec, data[i], &out) != DecodeResult::kOk) continue;
    switch (out.kind) {
      case MsgKind::kMeasurement: {
        const MeasPayload& m = out.meas;
        CheckTriple(m.i_inv_a, scale::kCurrentA, "i_inv_a");
        CheckTriple(m.v_pcc_v, scale::kVoltageV, "v_pcc_v");
        CheckTriple(m.v_grid_v, scale::kVoltageV, "v_grid_v");
        FUZZ_CHECK(InRange(m.v_dc_v, 0.0, 65535 * scale::kVdcV), "v_dc_v = %g", m.v_dc_v);
        FUZZ_CHECK(m.sample_bits == 16 && m.sample <= 0xFFFF, "sample %u/%d", m.sample, m.sample_bits);
        break;
      }
      case MsgKind::kCommand:
        CheckTriple(out.cmd.ref, out.cmd.mode == RefMode::kModulation ? scale::kModulation : scale::kVoltageV, "ref");
        break;
      default: break;
    }
    RoundTrip(out);
  }
  // Resynchronisation: a delimiter and a valid heartbeat frame after whatever came before.
  SerialEncoder enc;
  HeartbeatPayload hb;
  hb.uptime_ms = 1234;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  const std::size_t n = enc.EncodeHeartbeat(hb, true, w.data());
  PushChecked(dec, 0x00, &out);
  DecodeResult r = DecodeResult::kPartial;
  for (std::size_t i = 0; i < n; ++i) r = PushChecked(dec, w[i], &out);
  FUZZ_CHECK(r == DecodeResult::kOk || r == DecodeResult::kRepeated || r == DecodeResult::kBadCounter,
             "no resynchronisation after garbage: result %d", static_cast<int>(r));

  // COBS alone: the input as a payload (up to 1 KiB).
  const std::size_t m = size < 1024 ? size : 1024;
  std::vector<std::uint8_t> enc_buf(m + m / 254 + 2), dec_buf(m);
  const std::size_t el = CobsEncode(data, m, enc_buf.data());
  FUZZ_CHECK(el <= m + m / 254 + 1, "COBS encoded length %zu for %zu", el, m);
  for (std::size_t i = 0; i < el; ++i) FUZZ_CHECK(enc_buf[i] != 0, "COBS output holds a zero");
  std::size_t dl = 0;
  FUZZ_CHECK(CobsDecode(enc_buf.data(), el, dec_buf.data(), dec_buf.size(), &dl), "COBS decode of an encoding failed");
  FUZZ_CHECK(dl == m && (m == 0 || std::memcmp(dec_buf.data(), data, m) == 0), "COBS round trip differs");
  // And the input as an encoding, into an exact-size heap buffer (ASan sees any overrun).
  std::vector<std::uint8_t> small(m / 2);
  std::size_t sl = 0;
  if (CobsDecode(data, m, small.data(), small.size(), &sl)) FUZZ_CHECK(sl <= small.size(), "COBS length > cap");
  return 0;
}
