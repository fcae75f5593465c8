// The controller's front end to the gate-driver board over a serial link (docs/BOARD_PROTOCOL.md
// section 4): COBS + CRC-16 frames on a raw, non-blocking tty. Read()/Write()/WaitReadable() are
// real-time safe (no allocation, no blocking beyond the WaitReadable timeout). What the frames mean
// is the host session's (io_drivers/board/host_session.hpp); this class is the tty, the codec and the
// hang-up handling.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/bus_budget.hpp"
#include "io_drivers/board/host_session.hpp"
#include "io_drivers/board/serial_codec.hpp"
#include "io_drivers/frontend.hpp"
#include "io_drivers/serial/serial_port.hpp"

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
  // Hang-up (cable pulled, USB adapter gone, pty master closed: EIO / POLLHUP on the tty): the RT
  // thread stops using the port and a helper thread (non-RT) tries to reopen `device` every
  // reopen_period_s; the RT thread adopts the new descriptor at its next Read / Write. 0 = never.
  double reopen_period_s = 0.020;
};

// heartbeats_rx, faults_rx, last_board_heartbeat, last_fault: the host session's (board::HostLinkRx).
struct SerialLinkStats : board::HostLinkRx {
  board::SerialDecodeStats rx;
  board::SerialEncodeStats tx;
  std::uint64_t tx_partial = 0;  // writes the tty took only in part (the rest queued)
  std::uint64_t hangups = 0;     // EIO / hang-up on the tty: the link went down
  std::uint64_t reopens = 0;     // the device was opened again after a hang-up
  bool down = false;             // between a hang-up and the reopen
};

class SerialFrontEnd final : public FrontEnd {
 public:
  explicit SerialFrontEnd(SerialFrontEndConfig cfg);
  ~SerialFrontEnd() override { Close(); }
  bool Open(std::string* error) override;
  void Close() override;
  bool Read(Measurement* m) noexcept override;
  bool Write(const Command& c) noexcept override;
  bool WaitReadable(std::int64_t timeout_ns) noexcept override;
  const FrontEndStats& stats() const noexcept override { return session_.stats(); }
  const char* name() const noexcept override { return "serial"; }
  const SerialLinkStats& link_stats() const noexcept { return link_; }
  const SerialPort& port() const noexcept { return port_; }

 private:
  void Drain() noexcept;     // read everything available through the decoder
  bool Send(const std::uint8_t* p, std::size_t n) noexcept;  // false: the frame was dropped
  void FlushPending() noexcept;
  void OnHangup() noexcept;       // RT: stop using the port, hand it to the reopen helper
  bool LinkUp() noexcept;         // RT: false while down; adopts a reopened port
  void ReopenLoop();              // helper thread

  SerialFrontEndConfig cfg_;
  SerialPort port_;
  board::SerialEncoder enc_;
  board::SerialDecoder dec_;
  board::HostSession session_;
  SerialLinkStats link_;
  std::array<std::uint8_t, 256> txq_{};  // bytes the tty did not take yet
  std::size_t txq_n_ = 0;
  // 0 up (RT owns port_), 1 down (the helper owns port_ and reopens it), 2 reopened (handed back).
  std::atomic<int> link_state_{0};
  std::atomic<bool> stop_helper_{false};
  std::thread helper_;
};

}  // namespace svoc::io
