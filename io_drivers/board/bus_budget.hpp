// Bus budget of the board link (docs/BOARD_PROTOCOL.md section 6): worst-case frame lengths as
// Linux include/linux/can/length.h computes them (SFF, with intermission), bus time per exchange,
// load, and the highest exchange rate under a maximum load. Pure; not real-time (returns strings).
#pragma once

#include <string>
#include <vector>

namespace svoc::board {

// Classic CAN frame length in bits (SFF, intermission included): stuff(19 + 8 len + 16) + 9 + 3.
int CanClassicFrameBits(int len, bool worst_case_stuffing) noexcept;
// CAN FD frame length in bits (SFF, intermission included): stuff(22 + 8 len) + crc + 9 + 3.
int CanFdFrameBits(int len, bool worst_case_stuffing) noexcept;
// Bits of a CAN FD frame sent at the nominal rate with BRS: arbitration (17, stuffed 21) + ACK,
// EOF and intermission (12).
int CanFdNominalBits(bool worst_case_stuffing) noexcept;
// Smallest valid CAN FD payload length >= len (0..8, 12, 16, 20, 24, 32, 48, 64), -1 above 64.
int CanFdRoundLen(int len) noexcept;

enum class LinkKind { kClassic, kFd, kSerial, kVcan };

struct BusFrame {
  int len = 8;       // payload bytes (serial: wire bytes incl. COBS and delimiter)
  bool fd = false;   // CAN FD frame
  bool brs = true;   // bit-rate switch (FD only)
  double per_exchange = 1.0;  // frames per exchange (0 for periodic frames)
  double rate_hz = 0.0;       // periodic frames per second (heartbeats)
  int direction = 0;          // serial only: 0 board -> controller, 1 controller -> board
};

struct BusConfig {
  LinkKind kind = LinkKind::kClassic;
  double nominal_bps = 1e6;  // CAN nominal (arbitration) rate; serial: baud
  double data_bps = 5e6;     // CAN FD data-phase rate
  double max_load = 0.8;     // refuse above this load (0..1)
  int serial_bits_per_byte = 10;  // 8N1
};

// The protocol's frames for a link (exchange frames + 100 Hz heartbeats both ways).
std::vector<BusFrame> ProtocolFrames(LinkKind kind);

// Protocol v2's split frames for a link (docs/BOARD_PROTOCOL.md section 9): the exchange frames
// (classic: 6 x 8 B board -> controller + 5 x 8 B controller -> board; FD: 48 B + 48 B with BRS) and
// the 100 Hz heartbeats both ways. Empty for serial and vcan (the split is specified on CAN only).
std::vector<BusFrame> SplitFrames(LinkKind kind);

// Worst-case (stuffed) time of one frame on the bus, s.
double FrameTimeS(const BusConfig& cfg, const BusFrame& f);

struct BudgetReport {
  bool ok = false;
  double exchange_time_s = 0.0;   // worst-case bus time of one exchange (the busiest direction on serial)
  double periodic_load = 0.0;     // load of the periodic frames alone
  double load = 0.0;              // total at the requested rate
  double max_rate_hz = 0.0;       // highest exchange rate under max_load (infinite on vcan)
  int min_divider_20k = 0;        // smallest N such that 20 kHz / N fits (0: none up to 1000)
  std::string message;
};

// Budget for `exchange_rate_hz` exchanges per second with the protocol's frames (or `frames`).
BudgetReport ComputeBudget(const BusConfig& cfg, double exchange_rate_hz);
BudgetReport ComputeBudget(const BusConfig& cfg, double exchange_rate_hz, const std::vector<BusFrame>& frames);

}  // namespace svoc::board
