// The controller's front end to the gate-driver board over a serial link (docs/BOARD_PROTOCOL.md
// section 4): COBS + CRC-16 frames on a raw, non-blocking tty. Read()/Write()/WaitReadable() are
// real-time safe (no allocation, no blocking beyond the WaitReadable timeout).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "board_protocol.hpp"
#include "bus_budget.hpp"
#include "io_drivers/frontend.hpp"
#include "serial_codec.hpp"
#include "serial_port.hpp"

namespace svoc::io {

struct SerialFrontEndConfig {
  std::string device;             // e.g. /dev/ttyS1, /dev/ttyUSB0, a pty slave
  std::uint32_t baud = 5000000;   // any rate; non-standard ones through BOTHER
  double sample_period_s = 50e-6; // exchange period (t_s = sample * period)
  board::RefMode mode = board::RefMode::kVoltage;
  double heartbeat_period_s = board::kHeartbeatPeriodS;
  int adopt_fd = -1;              // use this already open tty fd instead of opening `device`
  // Bus budget (docs/BOARD_PROTOCOL.md section 6): Open() refuses an exchange rate (1 / period)
  // the baud rate cannot carry under max_load per direction. Off for a pty at any rate.
  bool enforce_budget = true;
  double max_load = 0.95;
};

struct SerialLinkStats {
  board::SerialDecodeStats rx;
  board::SerialEncodeStats tx;
  std::uint64_t heartbeats_rx = 0, faults_rx = 0;
  std::uint64_t tx_partial = 0;  // writes the tty took only in part (the rest queued)
  board::FaultPayload last_fault{};
  board::HeartbeatPayload last_board_heartbeat{};
};

class SerialFrontEnd final : public FrontEnd {
 public:
  explicit SerialFrontEnd(SerialFrontEndConfig cfg) : cfg_(std::move(cfg)) {}
  bool Open(std::string* error) override;
  void Close() override;
  bool Read(Measurement* m) noexcept override;
  bool Write(const Command& c) noexcept override;
  bool WaitReadable(std::int64_t timeout_ns) noexcept override;
  const FrontEndStats& stats() const noexcept override { return stats_; }
  const char* name() const noexcept override { return "serial"; }
  const SerialLinkStats& link_stats() const noexcept { return link_; }
  const SerialPort& port() const noexcept { return port_; }

 private:
  void Drain() noexcept;     // read everything available through the decoder
  bool Send(const std::uint8_t* p, std::size_t n) noexcept;
  void FlushPending() noexcept;

  SerialFrontEndConfig cfg_;
  SerialPort port_;
  board::SerialEncoder enc_;
  board::SerialDecoder dec_;
  FrontEndStats stats_;
  SerialLinkStats link_;
  Measurement pending_{};
  bool have_pending_ = false;
  bool have_sample_ = false;
  std::uint64_t last_sample_ = 0;
  std::uint64_t next_hb_sample_ = 0, hb_samples_ = 200;
  std::int64_t next_hb_ns_ = 0;
  std::int64_t start_ns_ = 0;
  std::array<std::uint8_t, 256> txq_{};  // bytes the tty did not take yet
  std::size_t txq_n_ = 0;
};

}  // namespace svoc::io
