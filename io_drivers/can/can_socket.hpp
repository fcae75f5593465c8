// A raw SocketCAN socket: classic and FD frames (CAN_RAW_FD_FRAMES), receive filters, all error
// classes enabled, receive timestamps (SO_TIMESTAMPING: hardware where the interface provides them,
// software otherwise), the kernel drop counter (SO_RXQ_OVFL), non-blocking I/O, ENOBUFS / EAGAIN on
// transmit counted, interface down (ENETDOWN / ENXIO) detected. Open() is not real-time safe;
// Receive()/Send() are (one system call, no allocation).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/can/can_errors.hpp"

namespace svoc::io {

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // SocketCAN semantics: (rx_id & mask) == (id & mask)
};

struct CanSocketConfig {
  std::string ifname = "vcan0";
  bool fd = true;                  // enable CAN FD frames (needs mtu 72 on the interface)
  std::vector<CanFilter> filters;  // empty: receive everything
  bool error_frames = true;        // CAN_RAW_ERR_FILTER = all error classes
  int rcvbuf_bytes = 0;            // 0: the kernel default
  int sndbuf_bytes = 0;
  bool loopback = true;            // CAN_RAW_LOOPBACK (other sockets on this host see our frames)
};

struct CanSocketStats {
  std::uint64_t rx_frames = 0, tx_frames = 0;
  std::uint64_t rx_error_frames = 0;
  std::uint64_t kernel_drops = 0;   // SO_RXQ_OVFL: frames the kernel dropped (socket queue full)
  std::uint64_t tx_enobufs = 0;     // ENOBUFS: device tx queue full
  std::uint64_t tx_eagain = 0;      // EAGAIN: socket send buffer full
  std::uint64_t tx_errors = 0;      // other send errors
  std::uint64_t rx_errors = 0;      // other receive errors
  std::uint64_t hw_stamps = 0, sw_stamps = 0;
  std::uint64_t iface_down_events = 0;
};

enum class CanRxKind : std::uint8_t { kNone, kData, kError, kDown };

struct CanRxFrame {
  board::CanFrame frame;
  CanErrorInfo error;           // kError only
  std::int64_t stamp_ns = 0;    // CLOCK_MONOTONIC; from the hardware or software stamp if present
  bool hw_stamp = false;
};

class CanSocket {
 public:
  CanSocket() = default;
  ~CanSocket() { Close(); }
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;

  bool Open(const CanSocketConfig& cfg, std::string* error);
  void Close() noexcept;
  int fd() const noexcept { return fd_; }
  bool fd_enabled() const noexcept { return fd_enabled_; }

  // One frame: kData / kError (into *out), kNone when nothing is queued, kDown when the interface
  // went down (ENETDOWN / ENXIO); other errors count in rx_errors and return kNone.
  CanRxKind Receive(CanRxFrame* out) noexcept;
  // Queues one frame. False if it was dropped (ENOBUFS / EAGAIN / interface down: counted).
  bool Send(const board::CanFrame& f) noexcept;
  bool WaitReadable(std::int64_t timeout_ns) noexcept;
  // True after an ENETDOWN until a frame is received or sent successfully again.
  bool link_down() const noexcept { return down_; }
  // Interface state from the kernel (IFF_UP && IFF_RUNNING); not real-time safe (ioctl).
  bool QueryInterfaceUp() const noexcept;
  const CanSocketStats& stats() const noexcept { return stats_; }

 private:
  int fd_ = -1;
  bool fd_enabled_ = false;
  bool down_ = false;
  std::uint32_t last_ovfl_ = 0;
  std::string ifname_;
  CanSocketStats stats_;
};

}  // namespace svoc::io
