// Fuzzes the CAN board-protocol decoder (io_drivers/board/can_codec.*): a stream of CAN / CAN FD frames
// through one CanDecoder (counter checks and classic measurement-group assembly carry state).
// Input: frames, each [selector][flags][len?][data...]: selector < 0xF0 picks one of the protocol's
// ids, else the next two bytes give a raw 11-bit id; flags bit 0 = FD, bit 1 = "length right for the
// id" (else the next byte % 65 is the length).
// Invariants, per frame:
//  - each rejected frame increments exactly one rejection counter by one and rejected() by one, the
//    result names it, and nothing is decoded (kind none); accepted frames leave rejected() unchanged;
//  - decoded values are finite and inside the int16 / uint16 scaling range of docs/BOARD_PROTOCOL.md;
//  - a completed classic measurement is exactly the last accepted frame of each of its 4 ids, and those
//    4 carry the same tag;
//  - round trip: re-encoding an accepted message and decoding that with a fresh decoder gives the same
//    message (when the encoder did not saturate), and the defined payload bytes are the same.
#include <array>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/wire.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc::board;
using svoc::fuzz::InRange;

namespace {

constexpr std::array<std::uint32_t, 12> kIds{id::kBoardFault, id::kCtrlHeartbeat, id::kBoardHeartbeat, id::kCmdVref,
                                             id::kCmdMod,     id::kCmdVrefFd,     id::kCmdModFd,       id::kMeasCurrent,
                                             id::kMeasVpcc,   id::kMeasVgrid,     id::kMeasStatus,     id::kMeasFd};

std::uint8_t RightLen(std::uint32_t cid) {
  if (cid == id::kMeasFd) return kMeasFdLen;
  if (cid == id::kCmdVrefFd || cid == id::kCmdModFd) return kCmdFdLen;
  return kClassicLen;
}
bool IsFdId(std::uint32_t cid) { return cid == id::kMeasFd || cid == id::kCmdVrefFd || cid == id::kCmdModFd; }

void CheckTriple(const std::array<double, 3>& v, double factor, const char* what) {
  for (double x : v) FUZZ_CHECK(InRange(x, -32768 * factor, 32767 * factor), "%s = %g", what, x);
}

void CheckMeas(const MeasPayload& m) {
  CheckTriple(m.i_inv_a, scale::kCurrentA, "i_inv_a");
  CheckTriple(m.v_pcc_v, scale::kVoltageV, "v_pcc_v");
  CheckTriple(m.v_grid_v, scale::kVoltageV, "v_grid_v");
  FUZZ_CHECK(InRange(m.v_dc_v, 0.0, 65535 * scale::kVdcV), "v_dc_v = %g", m.v_dc_v);
  FUZZ_CHECK(m.sample_bits == 32 || m.sample_bits == 24, "sample_bits %d", m.sample_bits);
  if (m.sample_bits == 24) FUZZ_CHECK(m.sample < (1u << 24), "24-bit sample %u", m.sample);
}

bool SameMeas(const MeasPayload& a, const MeasPayload& b) {
  return a.i_inv_a == b.i_inv_a && a.v_pcc_v == b.v_pcc_v && a.v_grid_v == b.v_grid_v && a.v_dc_v == b.v_dc_v &&
         a.status == b.status && a.sample == b.sample && a.sample_bits == b.sample_bits;
}
bool SameCmd(const CommandPayload& a, const CommandPayload& b) {
  return a.mode == b.mode && a.ref == b.ref && a.gate_enable == b.gate_enable && a.sample == b.sample &&
         a.sample_bits == b.sample_bits;
}

// Decodes frames[0..n) with a fresh decoder; the last must complete the message.
Decoded DecodeFresh(const CanFrame* frames, int n) {
  CanDecoder d;
  Decoded out;
  for (int k = 0; k < n; ++k) {
    const DecodeResult r = d.Decode(frames[k], &out);
    FUZZ_CHECK(r == (k + 1 == n ? DecodeResult::kOk : DecodeResult::kPartial), "re-decode frame %d: result %d", k,
               static_cast<int>(r));
  }
  return out;
}

void RoundTrip(const CanFrame& f, const Decoded& out) {
  CanEncoder enc;
  std::array<CanFrame, 4> fr{};
  switch (out.kind) {
    case MsgKind::kMeasurement: {
      const Variant v = out.meas.sample_bits == 32 ? Variant::kFd : Variant::kClassic;
      const int n = enc.EncodeMeasurement(out.meas, v, fr.data());
      const Decoded again = DecodeFresh(fr.data(), n);
      if (enc.stats().saturated == 0) {
        FUZZ_CHECK(SameMeas(again.meas, out.meas), "measurement round trip differs");
        if (v == Variant::kFd) {  // bytes 0..21 (signals, status) and 24..27 (sample); 22 reserved, 23 counter
          FUZZ_CHECK(std::memcmp(fr[0].data.data(), f.data.data(), 22) == 0, "FD measurement bytes differ");
          FUZZ_CHECK(std::memcmp(fr[0].data.data() + 24, f.data.data() + 24, 4) == 0, "FD sample bytes differ");
        }
      } else {  // saturated (raw -32768): the re-encoded message must be stable from now on
        CanEncoder enc2;
        enc2.EncodeMeasurement(again.meas, v, fr.data());
        FUZZ_CHECK(SameMeas(DecodeFresh(fr.data(), n).meas, again.meas), "measurement round trip not stable");
        FUZZ_CHECK(enc2.stats().saturated == 0, "saturated twice");
      }
      break;
    }
    case MsgKind::kCommand: {
      const Variant v = out.cmd.sample_bits == 32 ? Variant::kFd : Variant::kClassic;
      enc.EncodeCommand(out.cmd, v, fr.data());
      const Decoded again = DecodeFresh(fr.data(), 1);
      if (enc.stats().saturated == 0) {
        FUZZ_CHECK(SameCmd(again.cmd, out.cmd), "command round trip differs");
        // Classic: bytes 0..6 (refs, SAMPLE_TAG). FD: refs and SAMPLE (8..11); its tag byte 6 is redundant
        // (the decoder takes the sample from bytes 8..11 and does not check the tag against it).
        const bool fd_cmd = v == Variant::kFd;
        FUZZ_CHECK(std::memcmp(fr[0].data.data(), f.data.data(), fd_cmd ? 6 : 7) == 0, "command bytes differ");
        if (fd_cmd) FUZZ_CHECK(std::memcmp(fr[0].data.data() + 8, f.data.data() + 8, 4) == 0, "FD command sample differs");
        FUZZ_CHECK((fr[0].data[7] & 0x10) == (f.data[7] & 0x10), "gate-enable bit differs");
      } else {
        CanEncoder enc2;
        enc2.EncodeCommand(again.cmd, v, fr.data());
        FUZZ_CHECK(SameCmd(DecodeFresh(fr.data(), 1).cmd, again.cmd), "command round trip not stable");
      }
      break;
    }
    case MsgKind::kCtrlHeartbeat:
    case MsgKind::kBoardHeartbeat: {
      enc.EncodeHeartbeat(out.hb, out.kind == MsgKind::kBoardHeartbeat, fr.data());
      const Decoded again = DecodeFresh(fr.data(), 1);
      FUZZ_CHECK(again.kind == out.kind && again.hb.state == out.hb.state &&
                     again.hb.proto_version == out.hb.proto_version && again.hb.uptime_ms == out.hb.uptime_ms &&
                     again.hb.rx_errors == out.hb.rx_errors && again.hb.link_mode == out.hb.link_mode,
                 "heartbeat round trip differs");
      FUZZ_CHECK(std::memcmp(fr[0].data.data(), f.data.data(), 7) == 0, "heartbeat bytes differ");
      break;
    }
    case MsgKind::kFault: {
      enc.EncodeFault(out.fault, fr.data());
      const Decoded again = DecodeFresh(fr.data(), 1);
      FUZZ_CHECK(again.fault.code == out.fault.code && again.fault.status == out.fault.status &&
                     again.fault.sample == out.fault.sample,
                 "fault round trip differs");
      FUZZ_CHECK(std::memcmp(fr[0].data.data(), f.data.data(), 7) == 0, "fault bytes differ");
      break;
    }
    case MsgKind::kNone: FUZZ_CHECK(false, "kOk with kind none");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  svoc::fuzz::Reader in(data, size);
  CanDecoder dec;
  // The last accepted frame of MEAS_CURRENT, _VPCC, _VGRID, _STATUS (model of the group assembly).
  std::array<CanFrame, 4> last_part{};
  std::array<bool, 4> have_part{};
  while (!in.empty()) {
    CanFrame f;
    const std::uint8_t sel = in.U8();
    f.id = sel < 0xF0 ? kIds[sel % kIds.size()] : (in.U16() & 0x7FFu);
    const std::uint8_t flags = in.U8();
    if (flags & 0x02) {
      f.len = RightLen(f.id);
      f.fd = IsFdId(f.id);
    } else {
      f.len = static_cast<std::uint8_t>(in.U8() % 65);
      f.fd = flags & 0x01;
    }
    f.brs = f.fd && (flags & 0x04);
    in.Bytes(f.data.data(), f.len);

    const CanDecodeStats before = dec.stats();
    Decoded out;
    out.kind = MsgKind::kFault;  // must be reset by Decode
    const DecodeResult r = dec.Decode(f, &out);
    const CanDecodeStats& after = dec.stats();
    FUZZ_CHECK(after.lost_frames >= before.lost_frames && after.incomplete_groups >= before.incomplete_groups,
               "counters went backwards");
    const bool rejected = r != DecodeResult::kOk && r != DecodeResult::kPartial;
    if (rejected) {
      FUZZ_CHECK(after.rejected() == before.rejected() + 1, "rejected() %llu -> %llu",
                 static_cast<unsigned long long>(before.rejected()), static_cast<unsigned long long>(after.rejected()));
      FUZZ_CHECK(after.ok == before.ok && out.kind == MsgKind::kNone, "a rejected frame decoded something");
      FUZZ_CHECK(after.lost_frames == before.lost_frames, "a rejected frame counted lost frames");
    } else {
      FUZZ_CHECK(after.rejected() == before.rejected(), "an accepted frame was counted as rejected");
    }
    switch (r) {
      case DecodeResult::kUnknownId:
        FUZZ_CHECK(after.unknown_id == before.unknown_id + 1 && CanSlot(f.id) < 0, "unknown id 0x%x", f.id);
        continue;
      case DecodeResult::kBadLength:
        FUZZ_CHECK(after.bad_length == before.bad_length + 1, "bad_length not counted");
        FUZZ_CHECK(f.len != RightLen(f.id) || f.fd != IsFdId(f.id), "right length rejected: id 0x%x len %d", f.id,
                   f.len);
        continue;
      case DecodeResult::kRepeated: FUZZ_CHECK(after.repeated == before.repeated + 1, "repeated"); continue;
      case DecodeResult::kBadCounter: FUZZ_CHECK(after.bad_counter == before.bad_counter + 1, "bad_counter"); continue;
      case DecodeResult::kBadCrc:
      case DecodeResult::kBadFraming: FUZZ_CHECK(false, "serial-only result %d from the CAN decoder", static_cast<int>(r));
      case DecodeResult::kPartial:
      case DecodeResult::kOk: break;
    }
    FUZZ_CHECK(f.len == RightLen(f.id) && f.fd == IsFdId(f.id), "wrong length accepted: id 0x%x len %d fd %d", f.id,
               f.len, f.fd);
    const bool classic_meas = f.id >= id::kMeasCurrent && f.id <= id::kMeasStatus;
    if (classic_meas) {
      const std::size_t part = f.id - id::kMeasCurrent;
      last_part[part] = f;
      have_part[part] = true;
    }
    if (r == DecodeResult::kPartial) {
      FUZZ_CHECK(classic_meas && out.kind == MsgKind::kNone && after.ok == before.ok, "partial from id 0x%x", f.id);
      continue;
    }
    FUZZ_CHECK(after.ok == before.ok + 1 && out.kind != MsgKind::kNone, "ok not counted");
    if (out.kind == MsgKind::kMeasurement) {
      CheckMeas(out.meas);
      if (classic_meas) {  // the group is the last accepted frame of each part, all with one tag
        for (bool h : have_part) FUZZ_CHECK(h, "group completed without all parts");
        for (int k = 0; k < 3; ++k) FUZZ_CHECK(last_part[k].data[6] == last_part[3].data[4], "tags differ");
        MeasPayload want;
        const std::uint8_t* d3 = last_part[3].data.data();
        for (int k = 0; k < 3; ++k) {
          want.i_inv_a[k] = GetI16(last_part[0].data.data() + 2 * k) * scale::kCurrentA;
          want.v_pcc_v[k] = GetI16(last_part[1].data.data() + 2 * k) * scale::kVoltageV;
          want.v_grid_v[k] = GetI16(last_part[2].data.data() + 2 * k) * scale::kVoltageV;
        }
        want.v_dc_v = GetU16(d3) * scale::kVdcV;
        want.status = GetU16(d3 + 2);
        want.sample = static_cast<std::uint32_t>(d3[4] | (d3[5] << 8) | (d3[6] << 16));
        want.sample_bits = 24;
        FUZZ_CHECK(SameMeas(want, out.meas), "classic group is not the last frame of each part");
      }
    } else if (out.kind == MsgKind::kCommand) {
      const bool mod = out.cmd.mode == RefMode::kModulation;
      CheckTriple(out.cmd.ref, mod ? scale::kModulation : scale::kVoltageV, "ref");
    }
    RoundTrip(f, out);
  }
  return 0;
}
