// The controller's side of the board link (docs/BOARD_PROTOCOL.md sections 1, 5 and 7), apart from
// any transport: it turns decoded board frames into measurements (the board's sample counter
// widened to 64 bit, gaps and overwritten measurements counted, the board's heartbeat and fault
// report kept) and a command into the frames to send (the command payload, and a controller
// heartbeat every heartbeat period of wall-clock time and at least every heartbeat period of
// sample time, so a lock-step run faster than real time never starves the board's heartbeat
// monitor). Sans-IO: time comes in as `now_ns`, nothing is read or written, so it runs the same
// on CLOCK_MONOTONIC and on a test's fake clock. Used by the SocketCAN and the serial front ends.
// Pure, allocation-free, noexcept.
#pragma once

#include <cstdint>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/frontend.hpp"

namespace svoc::board {

struct HostSessionConfig {
  RefMode mode = RefMode::kVoltage;
  double heartbeat_period_s = kHeartbeatPeriodS;
  // The sample time t_s of a measurement: sample / exchange_rate_hz when that is > 0 (the CAN front
  // end's configuration), else sample * sample_period_s (the serial front end's).
  double exchange_rate_hz = 0.0;
  double sample_period_s = 50e-6;
};

// What the board said besides its measurements (the front ends' link statistics carry these).
struct HostLinkRx {
  std::uint64_t heartbeats_rx = 0, faults_rx = 0;
  HeartbeatPayload last_board_heartbeat{};
  FaultPayload last_fault{};
};

// The frames that answer one command: the command, preceded by a heartbeat when one is due.
struct HostTx {
  bool heartbeat = false;
  HeartbeatPayload hb{};
  CommandPayload cmd{};
};

class HostSession {
 public:
  explicit HostSession(const HostSessionConfig& cfg = {}) noexcept;
  // The link opened at now_ns: the uptime starts and the first heartbeat is due at once.
  void Start(std::int64_t now_ns) noexcept;

  // A frame the decoder accepted (rx_ns: its receive stamp). Commands and controller heartbeats
  // are not for this side and are ignored.
  void OnFrame(const Decoded& d, std::int64_t rx_ns) noexcept;
  // A frame the decoder rejected (bad CRC, length, counter, ...).
  void OnRejected() noexcept { ++stats_.decode_errors; }
  bool has_measurement() const noexcept { return have_pending_; }
  // The newest unread measurement, if any (true).
  bool TakeMeasurement(io::Measurement* m) noexcept;

  // The frames for command c at now_ns. `rx_rejected` is the decoder's rejection count (sent,
  // saturated, in the heartbeat's RX_ERRORS).
  HostTx OnCommand(const io::Command& c, std::int64_t now_ns, std::uint64_t rx_rejected) noexcept;
  // The outcome of sending them: a heartbeat not sent is a tx drop; a command sent or dropped.
  void OnHeartbeatSent(bool ok) noexcept;
  void OnCommandSent(bool ok) noexcept;
  // Transport-level losses (kernel queue overflow, controller overflow).
  void CountRxDropped(std::uint64_t n) noexcept { stats_.rx_dropped += n; }

  const io::FrontEndStats& stats() const noexcept { return stats_; }
  const HostLinkRx& rx() const noexcept { return rx_; }
  const HostSessionConfig& config() const noexcept { return cfg_; }

 private:
  HostSessionConfig cfg_;
  io::FrontEndStats stats_;
  HostLinkRx rx_;
  io::Measurement pending_{};
  bool have_pending_ = false;
  bool have_sample_ = false;
  std::uint64_t last_sample_ = 0;
  std::uint64_t next_hb_sample_ = 0, hb_samples_ = 200;
  std::int64_t next_hb_ns_ = 0, start_ns_ = 0;
};

}  // namespace svoc::board
