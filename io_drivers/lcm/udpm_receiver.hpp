// The bounded receive path of LCM udpm messages (svoc-rt's control and ops buses, svoc-plant's).
//
// Why not LCM's own: LCM 1.3.1 (the Debian package in use; the newest release, 1.5.x, too) reassembles
// fragmented messages (magic "LC03") by malloc()ing, on the FIRST fragment, the whole size its header
// claims (up to LCM_MAX_MESSAGE_SIZE = 256 MB) before any other fragment arrived, on its receive
// thread. In a process that locked its memory (mlockall(MCL_FUTURE)) with glibc trimming off, that
// allocation is faulted in and resident for good: 20 forged 2.6 KB headers cost svoc-rt ~260 MB of
// locked RSS and stalled the lock-step loop ~1.5 s. A message-size bound cannot be set from outside
// LCM (the 256 MB limit is compiled in), and no newer LCM changes it, so svoc-hil receives itself:
//
//   * one socket per bus, bound to the bus's group and port (SO_REUSEADDR, like LCM, so lcm-logger /
//     lcm-spy keep working beside it), joined to the group; IP_MULTICAST_ALL off (only this group);
//   * one fixed 64 KiB datagram buffer, allocated at Open(): whatever arrives, nothing else is
//     allocated per packet;
//   * only complete single-datagram messages ("LC02": magic, sequence number, channel, payload) are
//     delivered; fragments ("LC03") are dropped unread and counted (every message svoc-hil receives
//     fits in one datagram: the largest, status_t, is < 1 KB), as are malformed packets (too short,
//     bad magic, no / over-long channel name, truncated).
//
// Publishing stays with LCM (lcm::LCM::publish); an lcm::LCM that is never subscribed, polled or
// handled never opens LCM's receive path (LCM 1.3.1 sets it up lazily), so that path is never used.
// Open()/Close()/Subscribe() NOT real-time safe. Poll()/Wait() are allocation-free after Open(), for
// a non-RT I/O thread (they call the handlers on it). stats() is safe from any thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "io_drivers/lcm/lcm_url.hpp"

namespace svoc::io {

struct UdpmReceiverStats {
  std::uint64_t messages = 0;           // complete messages delivered to a handler
  std::uint64_t unsubscribed = 0;       // complete messages on a channel nobody here handles
  std::uint64_t fragments_dropped = 0;  // fragments of a message > 1 datagram: dropped, never buffered
  std::uint64_t malformed = 0;          // not an LCM packet: too short, bad magic, bad channel, truncated
};

class UdpmReceiver {
 public:
  // data / size: the message's payload (the LCM encoding); channel: its channel name.
  using Handler = std::function<void(const std::uint8_t* data, std::size_t size, std::string_view channel)>;

  explicit UdpmReceiver(LcmUrl url);
  ~UdpmReceiver();
  UdpmReceiver(const UdpmReceiver&) = delete;
  UdpmReceiver& operator=(const UdpmReceiver&) = delete;

  // Opens and joins the bus (udpm only). False + *error with the reason.
  bool Open(std::string* error);
  void Close();
  // Before Poll()/Wait() are called from another thread.
  void Subscribe(std::string channel, Handler h);
  // After Open(): a classic BPF socket filter that drops whole messages on these channels in the
  // kernel, before they are queued or wake anyone. For a tool that shares a bus with the 20 kHz
  // exchange but reads only its rare acks (svoc-fault on the control bus): at 2 x 20-30 k datagrams/s
  // its socket buffer would overflow and lose the ack it waits for. False + *error if refused.
  bool DropInKernel(const std::vector<std::string>& channels, std::string* error);
  int fd() const noexcept { return fd_; }
  // Reads the datagrams that are waiting (at most 64, so a flood cannot monopolise the caller), without
  // blocking, and dispatches them. Returns the number of messages delivered to handlers.
  int Poll() noexcept;
  // Waits at most timeout_ms for a datagram, then Poll(). Returns what Poll() returned (0: timeout).
  int Wait(int timeout_ms) noexcept;
  UdpmReceiverStats stats() const noexcept;
  const LcmUrl& url() const noexcept { return url_; }

  // The parse of one datagram (pure; for the tests and the fuzzer): the kind, and for kMessage the
  // channel and payload inside `pkt`.
  enum class Packet : std::uint8_t { kMessage, kFragment, kMalformed };
  static Packet Parse(const std::uint8_t* pkt, std::size_t len, std::string_view* channel,
                      const std::uint8_t** payload, std::size_t* payload_len) noexcept;
  // The filter program DropInKernel attaches (pure; for the tests): classic BPF over the datagram as
  // a UDP socket's filter sees it (the 8-byte UDP header, then the LCM packet). Each instruction is
  // {code, jt, jf, k}. Empty if a channel name is empty or longer than LCM allows (63).
  struct BpfInsn {
    std::uint16_t code;
    std::uint8_t jt, jf;
    std::uint32_t k;
  };
  static std::vector<BpfInsn> DropFilter(const std::vector<std::string>& channels);

 private:
  void Dispatch(const std::uint8_t* pkt, std::size_t len) noexcept;
  LcmUrl url_;
  int fd_ = -1;
  std::vector<std::uint8_t> buf_;
  std::vector<std::pair<std::string, Handler>> subs_;
  std::atomic<std::uint64_t> messages_{0}, unsubscribed_{0}, fragments_{0}, malformed_{0};
};

}  // namespace svoc::io
