#include "io_drivers/lcm/udpm_receiver.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace svoc::io {
namespace {

constexpr std::uint32_t kMagicShort = 0x4c433032;  // "LC02": a whole message in one datagram
constexpr std::uint32_t kMagicLong = 0x4c433033;   // "LC03": one fragment of a larger message
constexpr std::size_t kShortHeader = 8;            // magic, sequence number
constexpr std::size_t kMaxChannel = 63;            // LCM_MAX_CHANNEL_NAME_LENGTH
constexpr std::size_t kDatagram = 65536;           // the largest UDP payload, + 1 byte to see truncation
constexpr int kBurst = 64;                         // datagrams read per Poll()

std::uint32_t Be32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) << 24 | static_cast<std::uint32_t>(p[1]) << 16 |
         static_cast<std::uint32_t>(p[2]) << 8 | p[3];
}

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

UdpmReceiver::UdpmReceiver(LcmUrl url) : url_(std::move(url)) {}
UdpmReceiver::~UdpmReceiver() { Close(); }

bool UdpmReceiver::Open(std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = "LCM receive on " + url_.text + ": " + m;
    Close();
    return false;
  };
  if (!url_.network()) return fail("not a udpm bus");
  buf_.assign(kDatagram + 1, 0);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) return fail(Errno("socket"));
  int one = 1, zero = 0;
  if (::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) return fail(Errno("SO_REUSEADDR"));
  if (url_.recv_buf_size > 0) {
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &url_.recv_buf_size, sizeof url_.recv_buf_size);
  }
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(url_.group);  // only datagrams addressed to the group
  a.sin_port = htons(url_.port);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return fail(Errno("bind"));
  ip_mreq mreq{};
  mreq.imr_multiaddr.s_addr = htonl(url_.group);
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
    return fail(Errno("IP_ADD_MEMBERSHIP") + " (no multicast route? run under scripts/netns.sh)");
  }
  (void)::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero);
  return true;
}

void UdpmReceiver::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void UdpmReceiver::Subscribe(std::string channel, Handler h) { subs_.emplace_back(std::move(channel), std::move(h)); }

UdpmReceiver::Packet UdpmReceiver::Parse(const std::uint8_t* pkt, std::size_t len, std::string_view* channel,
                                         const std::uint8_t** payload, std::size_t* payload_len) noexcept {
  if (len < 4) return Packet::kMalformed;
  const std::uint32_t magic = Be32(pkt);
  if (magic == kMagicLong) return Packet::kFragment;
  if (magic != kMagicShort || len < kShortHeader + 1) return Packet::kMalformed;
  const auto* name = reinterpret_cast<const char*>(pkt + kShortHeader);
  const std::size_t room = len - kShortHeader;
  const void* nul = std::memchr(name, '\0', room < kMaxChannel + 1 ? room : kMaxChannel + 1);
  if (!nul) return Packet::kMalformed;  // no terminator within the datagram / the longest channel name
  const auto n = static_cast<std::size_t>(static_cast<const char*>(nul) - name);
  if (n == 0) return Packet::kMalformed;
  *channel = std::string_view(name, n);
  *payload = pkt + kShortHeader + n + 1;
  *payload_len = len - kShortHeader - n - 1;
  return Packet::kMessage;
}

void UdpmReceiver::Dispatch(const std::uint8_t* pkt, std::size_t len) noexcept {
  std::string_view channel;
  const std::uint8_t* payload = nullptr;
  std::size_t n = 0;
  switch (Parse(pkt, len, &channel, &payload, &n)) {
    case Packet::kFragment: fragments_.fetch_add(1, std::memory_order_relaxed); return;
    case Packet::kMalformed: malformed_.fetch_add(1, std::memory_order_relaxed); return;
    case Packet::kMessage: break;
  }
  for (auto& [name, h] : subs_) {
    if (name == channel) {
      messages_.fetch_add(1, std::memory_order_relaxed);
      h(payload, n, channel);
      return;
    }
  }
  unsubscribed_.fetch_add(1, std::memory_order_relaxed);
}

int UdpmReceiver::Poll() noexcept {
  if (fd_ < 0) return 0;
  const std::uint64_t before = messages_.load(std::memory_order_relaxed);
  // At most kBurst datagrams per call: a flood cannot keep the caller (an I/O thread that also sends)
  // from its other work.
  for (int i = 0; i < kBurst; ++i) {
    const ssize_t n = ::recv(fd_, buf_.data(), buf_.size(), MSG_TRUNC);
    if (n < 0) {
      if (errno == EINTR) continue;
      break;  // EAGAIN: nothing more waiting
    }
    if (static_cast<std::size_t>(n) > kDatagram) {  // cannot happen for UDP; never read past the buffer
      malformed_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    Dispatch(buf_.data(), static_cast<std::size_t>(n));
  }
  return static_cast<int>(messages_.load(std::memory_order_relaxed) - before);
}

int UdpmReceiver::Wait(int timeout_ms) noexcept {
  if (fd_ < 0) return 0;
  pollfd p{fd_, POLLIN, 0};
  const int r = ::poll(&p, 1, timeout_ms);
  if (r <= 0) return 0;
  return Poll();
}

UdpmReceiverStats UdpmReceiver::stats() const noexcept {
  UdpmReceiverStats s;
  s.messages = messages_.load(std::memory_order_relaxed);
  s.unsubscribed = unsubscribed_.load(std::memory_order_relaxed);
  s.fragments_dropped = fragments_.load(std::memory_order_relaxed);
  s.malformed = malformed_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace svoc::io
