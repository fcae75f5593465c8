#include "io_drivers/board/can_codec.hpp"

#include <cmath>

#include "io_drivers/board/wire.hpp"

namespace svoc::board {

namespace {

void PutTriple(std::uint8_t* p, const std::array<double, 3>& v, double factor, std::int32_t raw_max,
               std::uint64_t* sat) noexcept {
  for (int k = 0; k < 3; ++k) PutI16(p + 2 * k, ToInt16(v[k], factor, raw_max, sat));
}

void GetTriple(const std::uint8_t* p, std::array<double, 3>* v, double factor) noexcept {
  for (int k = 0; k < 3; ++k) (*v)[k] = GetI16(p + 2 * k) * factor;
}

void Start(CanFrame* f, std::uint32_t can_id, std::uint8_t len, bool fd) noexcept {
  f->id = can_id;
  f->len = len;
  f->fd = fd;
  f->brs = fd;
  f->data.fill(0);
}

}  // namespace

std::int16_t ToInt16(double value, double factor, std::int32_t raw_max, std::uint64_t* saturated) noexcept {
  if (std::isnan(value)) {
    ++*saturated;
    return 0;
  }
  double raw = std::nearbyint(value / factor);
  const double lim = static_cast<double>(raw_max);
  if (raw > lim) {
    ++*saturated;
    raw = lim;
  } else if (raw < -lim) {
    ++*saturated;
    raw = -lim;
  }
  return static_cast<std::int16_t>(raw);
}

std::uint16_t ToUint16(double value, double factor, std::uint64_t* saturated) noexcept {
  if (std::isnan(value)) {
    ++*saturated;
    return 0;
  }
  double raw = std::nearbyint(value / factor);
  if (raw > 65535.0) {
    ++*saturated;
    raw = 65535.0;
  } else if (raw < 0.0) {
    ++*saturated;
    raw = 0.0;
  }
  return static_cast<std::uint16_t>(raw);
}

int CanSlot(std::uint32_t can_id) noexcept {
  switch (can_id) {
    case id::kBoardFault: return 0;
    case id::kCtrlHeartbeat: return 1;
    case id::kBoardHeartbeat: return 2;
    case id::kCmdVref: return 3;
    case id::kCmdMod: return 4;
    case id::kCmdVrefFd: return 5;
    case id::kCmdModFd: return 6;
    case id::kMeasCurrent: return 7;
    case id::kMeasVpcc: return 8;
    case id::kMeasVgrid: return 9;
    case id::kMeasStatus: return 10;
    case id::kMeasFd: return 11;
    default: return -1;
  }
}

std::uint8_t CanEncoder::NextRc(std::uint32_t can_id) noexcept {
  const int s = CanSlot(can_id);
  std::uint8_t& rc = rc_[static_cast<std::size_t>(s < 0 ? 15 : s)];
  const std::uint8_t now = rc;
  rc = static_cast<std::uint8_t>((rc + 1) & 0x0F);
  ++stats_.frames;
  return now;
}

int CanEncoder::EncodeMeasurement(const MeasPayload& m, Variant v, CanFrame* out) noexcept {
  std::uint64_t* sat = &stats_.saturated;
  if (v == Variant::kFd) {
    CanFrame* f = out;
    Start(f, id::kMeasFd, kMeasFdLen, true);
    std::uint8_t* d = f->data.data();
    PutTriple(d + 0, m.i_inv_a, scale::kCurrentA, 32767, sat);
    PutTriple(d + 6, m.v_pcc_v, scale::kVoltageV, 32767, sat);
    PutTriple(d + 12, m.v_grid_v, scale::kVoltageV, 32767, sat);
    PutU16(d + 18, ToUint16(m.v_dc_v, scale::kVdcV, sat));
    PutU16(d + 20, m.status);
    d[23] = NextRc(id::kMeasFd);
    PutU32(d + 24, m.sample);
    return 1;
  }
  const auto tag = static_cast<std::uint8_t>(m.sample & 0xFF);
  const std::array<std::uint32_t, 3> ids{id::kMeasCurrent, id::kMeasVpcc, id::kMeasVgrid};
  const std::array<const std::array<double, 3>*, 3> vals{&m.i_inv_a, &m.v_pcc_v, &m.v_grid_v};
  const std::array<double, 3> factors{scale::kCurrentA, scale::kVoltageV, scale::kVoltageV};
  for (std::size_t k = 0; k < 3; ++k) {
    CanFrame* f = out + k;
    Start(f, ids[k], kClassicLen, false);
    PutTriple(f->data.data(), *vals[k], factors[k], 32767, sat);
    f->data[6] = tag;
    f->data[7] = NextRc(ids[k]);
  }
  CanFrame* f = out + 3;
  Start(f, id::kMeasStatus, kClassicLen, false);
  std::uint8_t* d = f->data.data();
  PutU16(d + 0, ToUint16(m.v_dc_v, scale::kVdcV, sat));
  PutU16(d + 2, m.status);
  d[4] = static_cast<std::uint8_t>(m.sample);
  d[5] = static_cast<std::uint8_t>(m.sample >> 8);
  d[6] = static_cast<std::uint8_t>(m.sample >> 16);
  d[7] = NextRc(id::kMeasStatus);
  return 4;
}

void CanEncoder::EncodeCommand(const CommandPayload& c, Variant v, CanFrame* out) noexcept {
  const bool fd = v == Variant::kFd;
  const bool mod = c.mode == RefMode::kModulation;
  const std::uint32_t cid = fd ? (mod ? id::kCmdModFd : id::kCmdVrefFd) : (mod ? id::kCmdMod : id::kCmdVref);
  Start(out, cid, fd ? kCmdFdLen : kClassicLen, fd);
  std::uint8_t* d = out->data.data();
  if (mod) {
    PutTriple(d, c.ref, scale::kModulation, scale::kModulationRawMax, &stats_.saturated);
  } else {
    PutTriple(d, c.ref, scale::kVoltageV, 32767, &stats_.saturated);
  }
  d[6] = static_cast<std::uint8_t>(c.sample & 0xFF);
  d[7] = static_cast<std::uint8_t>(NextRc(cid) | (c.gate_enable ? 0x10 : 0x00));
  if (fd) PutU32(d + 8, c.sample);
}

void CanEncoder::EncodeHeartbeat(const HeartbeatPayload& h, bool from_board, CanFrame* out) noexcept {
  const std::uint32_t cid = from_board ? id::kBoardHeartbeat : id::kCtrlHeartbeat;
  Start(out, cid, kClassicLen, false);
  std::uint8_t* d = out->data.data();
  d[0] = static_cast<std::uint8_t>(h.state);
  d[1] = h.proto_version;
  PutU32(d + 2, h.uptime_ms);
  d[6] = h.rx_errors;
  d[7] = static_cast<std::uint8_t>(NextRc(cid) | (static_cast<std::uint8_t>(h.link_mode) & 0x0F) << 4);
}

void CanEncoder::EncodeFault(const FaultPayload& fp, CanFrame* out) noexcept {
  Start(out, id::kBoardFault, kClassicLen, false);
  std::uint8_t* d = out->data.data();
  d[0] = static_cast<std::uint8_t>(fp.code);
  PutU16(d + 1, fp.status);
  PutU32(d + 3, fp.sample);
  d[7] = NextRc(id::kBoardFault);
}

DecodeResult CanDecoder::Decode(const CanFrame& f, Decoded* out) noexcept {
  out->kind = MsgKind::kNone;
  const int slot = CanSlot(f.id);
  if (slot < 0) {
    ++stats_.unknown_id;
    return DecodeResult::kUnknownId;
  }
  const bool is_fd_id = f.id == id::kMeasFd || f.id == id::kCmdVrefFd || f.id == id::kCmdModFd;
  const std::uint8_t want = f.id == id::kMeasFd ? kMeasFdLen : (is_fd_id ? kCmdFdLen : kClassicLen);
  if (f.len != want || f.fd != is_fd_id) {
    ++stats_.bad_length;
    return DecodeResult::kBadLength;
  }
  const std::uint8_t* d = f.data.data();
  const std::uint8_t rc = f.id == id::kMeasFd ? d[23] : d[7];
  switch (rc_[static_cast<std::size_t>(slot)].Check(rc, &stats_.lost_frames)) {
    case CounterVerdict::kRepeated: ++stats_.repeated; return DecodeResult::kRepeated;
    case CounterVerdict::kOld: ++stats_.bad_counter; return DecodeResult::kBadCounter;
    case CounterVerdict::kOk: break;
  }

  switch (f.id) {
    case id::kMeasFd: {
      MeasPayload& m = out->meas;
      GetTriple(d + 0, &m.i_inv_a, scale::kCurrentA);
      GetTriple(d + 6, &m.v_pcc_v, scale::kVoltageV);
      GetTriple(d + 12, &m.v_grid_v, scale::kVoltageV);
      m.v_dc_v = GetU16(d + 18) * scale::kVdcV;
      m.status = GetU16(d + 20);
      m.sample = GetU32(d + 24);
      m.sample_bits = 32;
      out->kind = MsgKind::kMeasurement;
      break;
    }
    case id::kMeasCurrent:
    case id::kMeasVpcc:
    case id::kMeasVgrid:
    case id::kMeasStatus: {
      const int part = static_cast<int>(f.id - id::kMeasCurrent);
      const std::uint8_t tag = f.id == id::kMeasStatus ? d[4] : d[6];
      if (parts_ != 0 && tag != group_tag_) {
        ++stats_.incomplete_groups;
        parts_ = 0;
      }
      if (parts_ == 0) group_tag_ = tag;
      switch (part) {
        case 0: GetTriple(d, &group_.i_inv_a, scale::kCurrentA); break;
        case 1: GetTriple(d, &group_.v_pcc_v, scale::kVoltageV); break;
        case 2: GetTriple(d, &group_.v_grid_v, scale::kVoltageV); break;
        default:
          group_.v_dc_v = GetU16(d) * scale::kVdcV;
          group_.status = GetU16(d + 2);
          group_.sample = static_cast<std::uint32_t>(d[4]) | (static_cast<std::uint32_t>(d[5]) << 8) |
                          (static_cast<std::uint32_t>(d[6]) << 16);
          group_.sample_bits = 24;
          break;
      }
      parts_ = static_cast<std::uint8_t>(parts_ | (1u << part));
      if (parts_ != 0x0F) return DecodeResult::kPartial;
      parts_ = 0;
      out->meas = group_;
      out->kind = MsgKind::kMeasurement;
      break;
    }
    case id::kCmdVref:
    case id::kCmdMod:
    case id::kCmdVrefFd:
    case id::kCmdModFd: {
      CommandPayload& c = out->cmd;
      const bool mod = f.id == id::kCmdMod || f.id == id::kCmdModFd;
      c.mode = mod ? RefMode::kModulation : RefMode::kVoltage;
      GetTriple(d, &c.ref, mod ? scale::kModulation : scale::kVoltageV);
      c.gate_enable = (d[7] & 0x10) != 0;
      if (is_fd_id) {
        c.sample = GetU32(d + 8);
        c.sample_bits = 32;
      } else {
        c.sample = d[6];
        c.sample_bits = 8;
      }
      out->kind = MsgKind::kCommand;
      break;
    }
    case id::kCtrlHeartbeat:
    case id::kBoardHeartbeat: {
      HeartbeatPayload& h = out->hb;
      h.state = static_cast<NodeState>(d[0]);
      h.proto_version = d[1];
      h.uptime_ms = GetU32(d + 2);
      h.rx_errors = d[6];
      h.link_mode = static_cast<LinkMode>(d[7] >> 4);
      out->kind = f.id == id::kCtrlHeartbeat ? MsgKind::kCtrlHeartbeat : MsgKind::kBoardHeartbeat;
      break;
    }
    default: {  // kBoardFault
      FaultPayload& fp = out->fault;
      fp.code = static_cast<FaultCode>(d[0]);
      fp.status = GetU16(d + 1);
      fp.sample = GetU32(d + 3);
      out->kind = MsgKind::kFault;
      break;
    }
  }
  ++stats_.ok;
  return DecodeResult::kOk;
}

}  // namespace svoc::board
