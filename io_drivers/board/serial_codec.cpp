#include "io_drivers/board/serial_codec.hpp"

#include "io_drivers/board/wire.hpp"

namespace svoc::board {

std::uint16_t Crc16CcittFalse(const std::uint8_t* data, std::size_t n) noexcept {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (data[i] << 8));
    for (int b = 0; b < 8; ++b) {
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? ((crc << 1) ^ 0x1021) : (crc << 1));
    }
  }
  return crc;
}

std::size_t CobsEncode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) noexcept {
  std::size_t code_at = 0, o = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
    } else {
      out[o++] = in[i];
      if (++code == 0xFF) {
        out[code_at] = code;
        code_at = o++;
        code = 1;
      }
    }
  }
  out[code_at] = code;
  return o;
}

bool CobsDecode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t cap,
                std::size_t* out_len) noexcept {
  std::size_t i = 0, o = 0;
  while (i < n) {
    const std::uint8_t code = in[i++];
    if (code == 0) return false;
    for (std::uint8_t k = 1; k < code; ++k) {
      if (i >= n || in[i] == 0 || o >= cap) return false;
      out[o++] = in[i++];
    }
    if (code != 0xFF && i < n) {
      if (o >= cap) return false;
      out[o++] = 0;
    }
  }
  *out_len = o;
  return true;
}

// ---- encoder ----

std::uint8_t SerialEncoder::NextRc(std::uint8_t type) noexcept {
  std::uint8_t& rc = rc_[type & 0x0F];
  const std::uint8_t now = rc;
  rc = static_cast<std::uint8_t>((rc + 1) & 0x0F);
  return static_cast<std::uint8_t>((type << 4) | now);
}

std::size_t SerialEncoder::Finish(std::uint8_t* raw, std::size_t n, std::uint8_t* out) noexcept {
  const std::uint16_t crc = Crc16CcittFalse(raw, n);
  raw[n] = static_cast<std::uint8_t>(crc >> 8);  // big-endian
  raw[n + 1] = static_cast<std::uint8_t>(crc);
  const std::size_t len = CobsEncode(raw, n + 2, out);
  out[len] = 0x00;
  ++stats_.frames;
  return len + 1;
}

std::size_t SerialEncoder::EncodeMeasurement(const MeasPayload& m, std::uint8_t* out) noexcept {
  std::array<std::uint8_t, kSerialMaxWireBytes> raw{};
  std::uint64_t* sat = &stats_.saturated;
  raw[0] = NextRc(stype::kMeas);
  for (int k = 0; k < 3; ++k) {
    PutI16(&raw[1 + 2 * k], ToInt16(m.i_inv_a[k], scale::kCurrentA, 32767, sat));
    PutI16(&raw[7 + 2 * k], ToInt16(m.v_pcc_v[k], scale::kVoltageV, 32767, sat));
  }
  PutU16(&raw[13], m.status);
  PutU16(&raw[15], static_cast<std::uint16_t>(m.sample));
  // Round-robin slot: sample % 4 == 0 carries the dc-link voltage (so the very first measurement has
  // it: the controller's dc-link protection needs it from sample 0), 1..3 the grid voltages a, b, c.
  const unsigned slot = m.sample % 4;
  if (slot == 0) {
    PutU16(&raw[17], ToUint16(m.v_dc_v, scale::kVdcV, sat));
  } else {
    PutI16(&raw[17], ToInt16(m.v_grid_v[slot - 1], scale::kVoltageV, 32767, sat));
  }
  return Finish(raw.data(), kSerialMeasRawBytes - 2, out);
}

std::size_t SerialEncoder::EncodeCommand(const CommandPayload& c, std::uint8_t* out) noexcept {
  std::array<std::uint8_t, kSerialMaxWireBytes> raw{};
  const bool mod = c.mode == RefMode::kModulation;
  raw[0] = NextRc(mod ? stype::kCmdMod : stype::kCmdVref);
  for (int k = 0; k < 3; ++k) {
    PutI16(&raw[1 + 2 * k], mod ? ToInt16(c.ref[k], scale::kModulation, scale::kModulationRawMax, &stats_.saturated)
                                : ToInt16(c.ref[k], scale::kVoltageV, 32767, &stats_.saturated));
  }
  raw[7] = c.gate_enable ? 0x01 : 0x00;
  PutU16(&raw[8], static_cast<std::uint16_t>(c.sample));
  return Finish(raw.data(), kSerialCmdRawBytes - 2, out);
}

std::size_t SerialEncoder::EncodeHeartbeat(const HeartbeatPayload& h, bool from_board, std::uint8_t* out) noexcept {
  std::array<std::uint8_t, kSerialMaxWireBytes> raw{};
  raw[0] = NextRc(from_board ? stype::kBoardHeartbeat : stype::kCtrlHeartbeat);
  raw[1] = static_cast<std::uint8_t>(h.state);
  raw[2] = h.proto_version;
  PutU32(&raw[3], h.uptime_ms);
  raw[7] = h.rx_errors;
  return Finish(raw.data(), kSerialHeartbeatRawBytes - 2, out);
}

std::size_t SerialEncoder::EncodeFault(const FaultPayload& f, std::uint8_t* out) noexcept {
  std::array<std::uint8_t, kSerialMaxWireBytes> raw{};
  raw[0] = NextRc(stype::kFault);
  raw[1] = static_cast<std::uint8_t>(f.code);
  PutU16(&raw[2], f.status);
  PutU32(&raw[4], f.sample);
  return Finish(raw.data(), kSerialFaultRawBytes - 2, out);
}

// ---- decoder ----

DecodeResult SerialDecoder::Push(std::uint8_t byte, Decoded* out) noexcept {
  ++stats_.bytes;
  out->kind = MsgKind::kNone;
  if (byte != 0x00) {
    if (n_ < buf_.size()) {
      buf_[n_++] = byte;
    } else {
      overflow_ = true;  // too long: garbage, keep discarding up to the delimiter
    }
    return DecodeResult::kPartial;
  }
  if (overflow_) {
    overflow_ = false;
    n_ = 0;
    ++stats_.framing_errors;
    ++stats_.resyncs;
    return DecodeResult::kBadFraming;
  }
  if (n_ == 0) return DecodeResult::kPartial;  // idle delimiter
  const DecodeResult r = Complete(out);
  n_ = 0;
  if (r != DecodeResult::kOk) {
    ++stats_.resyncs;
  } else {
    ++stats_.ok;
  }
  return r;
}

DecodeResult SerialDecoder::Complete(Decoded* out) noexcept {
  std::array<std::uint8_t, kSerialMaxWireBytes> raw{};
  std::size_t len = 0;
  if (!CobsDecode(buf_.data(), n_, raw.data(), raw.size(), &len) || len < 3) {
    ++stats_.framing_errors;
    return DecodeResult::kBadFraming;
  }
  const std::uint16_t crc = static_cast<std::uint16_t>((raw[len - 2] << 8) | raw[len - 1]);
  if (Crc16CcittFalse(raw.data(), len - 2) != crc) {
    ++stats_.crc_errors;
    return DecodeResult::kBadCrc;
  }
  const std::uint8_t type = raw[0] >> 4;
  std::size_t want = 0;
  switch (type) {
    case stype::kMeas: want = kSerialMeasRawBytes; break;
    case stype::kCmdVref:
    case stype::kCmdMod: want = kSerialCmdRawBytes; break;
    case stype::kCtrlHeartbeat:
    case stype::kBoardHeartbeat: want = kSerialHeartbeatRawBytes; break;
    case stype::kFault: want = kSerialFaultRawBytes; break;
    default: ++stats_.unknown_type; return DecodeResult::kUnknownId;
  }
  if (len != want) {
    ++stats_.bad_length;
    return DecodeResult::kBadLength;
  }
  switch (rc_[type].Check(raw[0] & 0x0F, &stats_.lost_frames)) {
    case CounterVerdict::kRepeated: ++stats_.repeated; return DecodeResult::kRepeated;
    case CounterVerdict::kOld: ++stats_.bad_counter; return DecodeResult::kBadCounter;
    case CounterVerdict::kOk: break;
  }
  const std::uint8_t* d = raw.data();
  switch (type) {
    case stype::kMeas: {
      MeasPayload& m = out->meas;
      for (int k = 0; k < 3; ++k) {
        m.i_inv_a[k] = GetI16(d + 1 + 2 * k) * scale::kCurrentA;
        m.v_pcc_v[k] = GetI16(d + 7 + 2 * k) * scale::kVoltageV;
      }
      m.status = GetU16(d + 13);
      m.sample = GetU16(d + 15);
      m.sample_bits = 16;
      const unsigned slot = m.sample % 4;  // 0: dc link, 1..3: grid a, b, c (see EncodeMeasurement)
      aux_[slot] = slot == 0 ? GetU16(d + 17) * scale::kVdcV : GetI16(d + 17) * scale::kVoltageV;
      m.v_dc_v = aux_[0];
      m.v_grid_v = {aux_[1], aux_[2], aux_[3]};
      out->kind = MsgKind::kMeasurement;
      break;
    }
    case stype::kCmdVref:
    case stype::kCmdMod: {
      CommandPayload& c = out->cmd;
      const bool mod = type == stype::kCmdMod;
      c.mode = mod ? RefMode::kModulation : RefMode::kVoltage;
      for (int k = 0; k < 3; ++k) c.ref[k] = GetI16(d + 1 + 2 * k) * (mod ? scale::kModulation : scale::kVoltageV);
      c.gate_enable = (d[7] & 0x01) != 0;
      c.sample = GetU16(d + 8);
      c.sample_bits = 16;
      out->kind = MsgKind::kCommand;
      break;
    }
    case stype::kCtrlHeartbeat:
    case stype::kBoardHeartbeat: {
      HeartbeatPayload& h = out->hb;
      h.state = static_cast<NodeState>(d[1]);
      h.proto_version = d[2];
      h.uptime_ms = GetU32(d + 3);
      h.rx_errors = d[7];
      out->kind = type == stype::kCtrlHeartbeat ? MsgKind::kCtrlHeartbeat : MsgKind::kBoardHeartbeat;
      break;
    }
    default: {
      FaultPayload& f = out->fault;
      f.code = static_cast<FaultCode>(d[1]);
      f.status = GetU16(d + 2);
      f.sample = GetU32(d + 4);
      out->kind = MsgKind::kFault;
      break;
    }
  }
  return DecodeResult::kOk;
}

}  // namespace svoc::board
