#include "io_drivers/board/bus_budget.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "io_drivers/board/serial_codec.hpp"

namespace svoc::board {

namespace {
// include/linux/can/length.h
constexpr int kCcHeaderSff = 19;
constexpr int kFdHeaderSff = 22;
constexpr int kCcCrcField = 16;
constexpr int kFdCrc17Field = 28;
constexpr int kFdCrc21Field = 33;
constexpr int kFooter = 9;
constexpr int kIntermission = 3;
constexpr int Stuff(int n, bool on) { return on ? n + (n - 1) / 4 : n; }
}  // namespace

int CanClassicFrameBits(int len, bool worst_case_stuffing) noexcept {
  return Stuff(kCcHeaderSff + 8 * len + kCcCrcField, worst_case_stuffing) + kFooter + kIntermission;
}

int CanFdFrameBits(int len, bool worst_case_stuffing) noexcept {
  return Stuff(kFdHeaderSff + 8 * len, worst_case_stuffing) + (len <= 16 ? kFdCrc17Field : kFdCrc21Field) +
         kFooter + kIntermission;
}

int CanFdNominalBits(bool worst_case_stuffing) noexcept {
  // SOF, 11-bit id, RRS, IDE, FDF, res, BRS: 17 bits before the switch; ACK, EOF, intermission after.
  return Stuff(17, worst_case_stuffing) + kFooter + kIntermission;
}

int CanFdRoundLen(int len) noexcept {
  static constexpr int kLens[] = {12, 16, 20, 24, 32, 48, 64};
  if (len <= 8) return len < 0 ? 0 : len;
  for (int l : kLens) {
    if (len <= l) return l;
  }
  return -1;
}

std::vector<BusFrame> ProtocolFrames(LinkKind kind) {
  const double hb = 1.0 / kHeartbeatPeriodS;
  switch (kind) {
    case LinkKind::kClassic:
      return {
          {8, false, false, 4.0, 0.0, 0},  // MEAS_CURRENT, _VPCC, _VGRID, _STATUS
          {8, false, false, 1.0, 0.0, 1},  // CMD_VREF / CMD_MOD
          {8, false, false, 0.0, hb, 0},   // BOARD_HEARTBEAT
          {8, false, false, 0.0, hb, 1},   // CTRL_HEARTBEAT
      };
    case LinkKind::kFd:
      return {
          {kMeasFdLen, true, true, 1.0, 0.0, 0},  // MEAS_FD
          {kCmdFdLen, true, true, 1.0, 0.0, 1},   // CMD_*_FD
          {8, false, false, 0.0, hb, 0},
          {8, false, false, 0.0, hb, 1},
      };
    case LinkKind::kSerial:
      return {
          {static_cast<int>(kSerialMeasWireBytes), false, false, 1.0, 0.0, 0},
          {static_cast<int>(kSerialCmdWireBytes), false, false, 1.0, 0.0, 1},
          {static_cast<int>(kSerialHeartbeatWireBytes), false, false, 0.0, hb, 0},
          {static_cast<int>(kSerialHeartbeatWireBytes), false, false, 0.0, hb, 1},
      };
    case LinkKind::kVcan:
      return {};
  }
  return {};
}

std::vector<BusFrame> SplitFrames(LinkKind kind) {
  namespace c = svoc::board::core;
  const double hb = 1.0 / kHeartbeatPeriodS;
  switch (kind) {
    case LinkKind::kClassic:
      return {
          {c::kSplitClassicLen, false, false, c::kSplitMeasFrames, 0.0, 0},  // SPLIT_MEAS_0 .. _5
          {c::kSplitClassicLen, false, false, c::kSplitRefFrames, 0.0, 1},   // SPLIT_REF_0 .. _4
          {8, false, false, 0.0, hb, 0},                                     // BOARD_HEARTBEAT
          {8, false, false, 0.0, hb, 1},                                     // CTRL_HEARTBEAT
      };
    case LinkKind::kFd:
      return {
          {c::kSplitFdLen, true, true, 1.0, 0.0, 0},  // SPLIT_MEAS_FD
          {c::kSplitFdLen, true, true, 1.0, 0.0, 1},  // SPLIT_REF_FD
          {8, false, false, 0.0, hb, 0},
          {8, false, false, 0.0, hb, 1},
      };
    case LinkKind::kSerial:
    case LinkKind::kVcan:
      return {};
  }
  return {};
}

double FrameTimeS(const BusConfig& cfg, const BusFrame& f) {
  if (cfg.kind == LinkKind::kVcan) return 0.0;
  if (cfg.kind == LinkKind::kSerial) return f.len * cfg.serial_bits_per_byte / cfg.nominal_bps;
  if (!f.fd) return CanClassicFrameBits(f.len, true) / cfg.nominal_bps;
  const int bits = CanFdFrameBits(f.len, true);
  if (!f.brs) return bits / cfg.nominal_bps;
  const int nom = CanFdNominalBits(true);
  return nom / cfg.nominal_bps + (bits - nom) / cfg.data_bps;
}

BudgetReport ComputeBudget(const BusConfig& cfg, double exchange_rate_hz) {
  return ComputeBudget(cfg, exchange_rate_hz, ProtocolFrames(cfg.kind));
}

BudgetReport ComputeBudget(const BusConfig& cfg, double exchange_rate_hz, const std::vector<BusFrame>& frames) {
  BudgetReport r;
  char buf[512];
  if (cfg.kind == LinkKind::kVcan) {
    r.ok = true;
    r.max_rate_hz = std::numeric_limits<double>::infinity();
    r.min_divider_20k = 1;
    r.message = "vcan: no bit timing, no bus budget";
    return r;
  }
  // CAN: one shared medium (both directions add up). Serial: full duplex, the busier direction counts.
  const int ndir = cfg.kind == LinkKind::kSerial ? 2 : 1;
  double worst_exchange = 0.0, worst_periodic = 0.0;
  for (int dir = 0; dir < ndir; ++dir) {
    double ex = 0.0, per = 0.0;
    for (const BusFrame& f : frames) {
      if (ndir == 2 && f.direction != dir) continue;
      const double t = FrameTimeS(cfg, f);
      ex += t * f.per_exchange;
      per += t * f.rate_hz;
    }
    const double load_dir = ex * exchange_rate_hz + per;
    if (dir == 0 || load_dir > r.load) {
      r.load = load_dir;
      worst_exchange = ex;
      worst_periodic = per;
    }
  }
  r.exchange_time_s = worst_exchange;
  r.periodic_load = worst_periodic;
  r.max_rate_hz = worst_exchange > 0.0 ? std::max(0.0, (cfg.max_load - worst_periodic) / worst_exchange) : 0.0;
  if (ndir == 2) {  // per direction: the max rate is the smaller of the two directions
    for (int dir = 0; dir < 2; ++dir) {
      double ex = 0.0, per = 0.0;
      for (const BusFrame& f : frames) {
        if (f.direction != dir) continue;
        ex += FrameTimeS(cfg, f) * f.per_exchange;
        per += FrameTimeS(cfg, f) * f.rate_hz;
      }
      if (ex > 0.0) r.max_rate_hz = std::min(r.max_rate_hz, std::max(0.0, (cfg.max_load - per) / ex));
    }
  }
  r.min_divider_20k = 0;
  for (int n = 1; n <= 1000; ++n) {
    if (20000.0 / n <= r.max_rate_hz) {
      r.min_divider_20k = n;
      break;
    }
  }
  r.ok = r.load <= cfg.max_load;
  if (r.ok) {
    std::snprintf(buf, sizeof buf,
                  "bus budget ok: %.1f us per exchange, load %.1f %% at %.0f Hz (max %.1f %%); highest rate %.0f Hz",
                  worst_exchange * 1e6, r.load * 100.0, exchange_rate_hz, cfg.max_load * 100.0, r.max_rate_hz);
  } else {
    std::snprintf(buf, sizeof buf,
                  "bus budget exceeded: %.1f us of worst-case bus time per exchange, load %.1f %% at %.0f Hz "
                  "> max %.1f %%; the highest exchange rate that fits is %.0f Hz (20 kHz / %d = %.0f Hz)",
                  worst_exchange * 1e6, r.load * 100.0, exchange_rate_hz, cfg.max_load * 100.0, r.max_rate_hz,
                  r.min_divider_20k, r.min_divider_20k > 0 ? 20000.0 / r.min_divider_20k : 0.0);
  }
  r.message = buf;
  return r;
}

}  // namespace svoc::board
