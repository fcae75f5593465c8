#include "io_drivers/lcm/udpm_sender.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace svoc::io {
namespace {
constexpr std::uint32_t kMagicShort = 0x4c433032;  // "LC02"
constexpr std::size_t kMaxChannel = 63;            // LCM_MAX_CHANNEL_NAME_LENGTH
// LCM 1.3.1 sends channel + NUL + payload of up to 1400 bytes (LCM_SHORT_MESSAGE_MAX_SIZE) in one
// datagram and fragments anything larger; so does this sender, which refuses the larger ones.
constexpr std::size_t kMaxShortPayload = 1400;
constexpr std::size_t kMaxDatagram = 8 + kMaxShortPayload;

void PutBe32(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}
}  // namespace

UdpmSender::UdpmSender(LcmUrl url) : url_(std::move(url)) {}
UdpmSender::~UdpmSender() { Close(); }

bool UdpmSender::Open(std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = "LCM send on " + url_.text + ": " + m + ": " + std::strerror(errno);
    Close();
    return false;
  };
  if (!url_.network()) {
    if (error) *error = "LCM send on " + url_.text + ": not a udpm bus";
    return false;
  }
  buf_.assign(kMaxDatagram, 0);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) return fail("socket");
  const int ttl = url_.ttl, one = 1;
  if (::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0) return fail("IP_MULTICAST_TTL");
  if (::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &one, sizeof one) != 0) return fail("IP_MULTICAST_LOOP");
  dest_.sin_family = AF_INET;
  dest_.sin_addr.s_addr = htonl(url_.group);
  dest_.sin_port = htons(url_.port);
  return true;
}

void UdpmSender::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool UdpmSender::Header(const char* channel, std::size_t* payload_offset) noexcept {
  if (fd_ < 0) return false;
  const std::size_t n = std::strlen(channel);
  if (n == 0 || n > kMaxChannel) return false;
  PutBe32(buf_.data(), kMagicShort);
  PutBe32(buf_.data() + 4, seq_);
  std::memcpy(buf_.data() + 8, channel, n + 1);
  *payload_offset = 8 + n + 1;
  return true;
}

bool UdpmSender::SendDatagram(std::size_t size) noexcept {
  for (;;) {
    const ssize_t r = ::sendto(fd_, buf_.data(), size, 0, reinterpret_cast<const sockaddr*>(&dest_), sizeof dest_);
    if (r == static_cast<ssize_t>(size)) break;
    if (r < 0 && errno == EINTR) continue;
    ++errors_;
    return false;
  }
  ++seq_;
  ++sent_;
  return true;
}

bool UdpmSender::Send(const char* channel, const std::uint8_t* payload, std::size_t size) noexcept {
  std::size_t off = 0;
  if (!Header(channel, &off) || size > buf_.size() - off) return false;
  std::memcpy(buf_.data() + off, payload, size);
  return SendDatagram(off + size);
}

}  // namespace svoc::io
