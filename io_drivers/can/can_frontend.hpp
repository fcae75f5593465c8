// The controller's front end to the gate-driver board over SocketCAN (classic or FD variant,
// docs/BOARD_PROTOCOL.md section 3). Open() checks the bus budget of the configured physical bus
// and refuses a configuration above the maximum load. Read()/Write()/WaitReadable() are real-time
// safe: non-blocking system calls, no allocation. What the frames mean is the host session's
// (io_drivers/board/host_session.hpp); this class is the socket, the codec and the error frames.
#pragma once

#include <cstdint>
#include <string>

#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/bus_budget.hpp"
#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/host_session.hpp"
#include "io_drivers/can/can_socket.hpp"
#include "io_drivers/frontend.hpp"

namespace svoc::io {

struct CanFrontEndConfig {
  std::string ifname = "vcan0";
  board::Variant variant = board::Variant::kFd;
  board::RefMode mode = board::RefMode::kVoltage;
  double exchange_rate_hz = 20000.0;     // = the loop rate; t_s = sample / rate
  double heartbeat_period_s = board::kHeartbeatPeriodS;
  // Bus budget of the physical bus (kVcan: none). kind kClassic / kFd must match the variant.
  board::BusConfig bus{board::LinkKind::kVcan, 1e6, 5e6, 0.8, 10};
  int rcvbuf_bytes = 0;
  int max_frames_per_read = 64;          // bound on the work of one Read()
};

// heartbeats_rx, faults_rx, last_board_heartbeat, last_fault: the host session's (board::HostLinkRx).
struct CanLinkStats : board::HostLinkRx {
  board::CanDecodeStats rx;
  board::CanEncodeStats tx;
  std::uint64_t error_frames = 0, bus_off = 0, error_passive = 0, error_warning = 0, restarted = 0;
  std::uint64_t back_to_active = 0, controller_overflow = 0, bus_errors = 0;
  bool bus_off_now = false;      // since the last bus-off, until a restart
  bool link_down = false;        // interface down (ENETDOWN), until traffic flows again
  CanErrorInfo last_error{};
};

class CanFrontEnd final : public FrontEnd {
 public:
  explicit CanFrontEnd(CanFrontEndConfig cfg);
  bool Open(std::string* error) override;
  void Close() override;
  bool Read(Measurement* m) noexcept override;
  bool Write(const Command& c) noexcept override;
  bool WaitReadable(std::int64_t timeout_ns) noexcept override;
  const FrontEndStats& stats() const noexcept override { return session_.stats(); }
  const char* name() const noexcept override { return "socketcan"; }
  const CanLinkStats& link_stats() const noexcept { return link_; }
  const CanSocketStats& socket_stats() const noexcept { return sock_.stats(); }
  const board::BudgetReport& budget() const noexcept { return budget_; }
  // The receive filters the front end installs (board -> controller ids).
  static std::vector<CanFilter> BoardFilters();

 private:
  void Drain() noexcept;
  void OnErrorFrame(const CanErrorInfo& e) noexcept;
  CanFrontEndConfig cfg_;
  CanSocket sock_;
  board::CanEncoder enc_;
  board::CanDecoder dec_;
  board::HostSession session_;
  board::BudgetReport budget_;
  CanLinkStats link_;
  std::uint64_t last_kernel_drops_ = 0;
};

}  // namespace svoc::io
