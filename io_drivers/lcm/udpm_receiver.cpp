#include "io_drivers/lcm/udpm_receiver.hpp"

#include <arpa/inet.h>
#include <linux/filter.h>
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

// Layout seen by the filter: [0, 8) UDP header, [8, 12) LCM magic, [12, 16) sequence number, [16, ...)
// the channel name and its NUL. Per channel: a length check, its name + NUL compared 4 bytes (then 1)
// at a time, a match returns 0 (drop); any mismatch goes on to the next channel; the end keeps the
// datagram whole. A load past the end of a datagram would end the program with "drop", hence the
// length check first.
std::vector<UdpmReceiver::BpfInsn> UdpmReceiver::DropFilter(const std::vector<std::string>& channels) {
  constexpr std::uint16_t kLdLen = BPF_LD | BPF_W | BPF_LEN, kLdW = BPF_LD | BPF_W | BPF_ABS,
                          kLdB = BPF_LD | BPF_B | BPF_ABS, kJeq = BPF_JMP | BPF_JEQ | BPF_K,
                          kJge = BPF_JMP | BPF_JGE | BPF_K, kRet = BPF_RET | BPF_K;
  constexpr std::uint32_t kName = 16, kKeep = 0xFFFFFFFFu;
  std::vector<BpfInsn> p;
  p.push_back({kLdW, 0, 0, 8});
  p.push_back({kJeq, 0, 0, kMagicShort});  // jf patched to "keep" below
  for (const std::string& c : channels) {
    if (c.empty() || c.size() > kMaxChannel) return {};
    const std::string name = c + '\0';
    const std::size_t words = name.size() / 4, bytes = name.size() % 4;
    const auto size = static_cast<std::uint8_t>(2 + 2 * words + 2 * bytes + 1);
    const std::size_t start = p.size();
    auto miss = [&] { return static_cast<std::uint8_t>(size - (p.size() - start) - 1); };
    p.push_back({kLdLen, 0, 0, 0});
    p.push_back({kJge, 0, miss(), static_cast<std::uint32_t>(kName + name.size())});
    for (std::size_t w = 0; w < words; ++w) {
      p.push_back({kLdW, 0, 0, static_cast<std::uint32_t>(kName + 4 * w)});
      p.push_back({kJeq, 0, miss(), Be32(reinterpret_cast<const std::uint8_t*>(name.data()) + 4 * w)});
    }
    for (std::size_t b = 0; b < bytes; ++b) {
      const std::size_t at = 4 * words + b;
      p.push_back({kLdB, 0, 0, static_cast<std::uint32_t>(kName + at)});
      p.push_back({kJeq, 0, miss(), static_cast<std::uint8_t>(name[at])});
    }
    p.push_back({kRet, 0, 0, 0});  // this channel: drop
  }
  p.push_back({kRet, 0, 0, kKeep});
  p[1].jf = static_cast<std::uint8_t>(p.size() - 1 - 2);  // not "LC02": keep (fragments are counted here)
  return p;
}

bool UdpmReceiver::DropInKernel(const std::vector<std::string>& channels, std::string* error) {
  const std::vector<BpfInsn> prog = DropFilter(channels);
  if (prog.empty() || prog.size() > 255 || fd_ < 0) {
    if (error) *error = "LCM receive on " + url_.text + ": cannot filter these channels (names 1..63 bytes, after Open())";
    return false;
  }
  std::vector<sock_filter> f;
  for (const BpfInsn& i : prog) f.push_back(sock_filter{i.code, i.jt, i.jf, i.k});
  sock_fprog fp{static_cast<unsigned short>(f.size()), f.data()};
  if (::setsockopt(fd_, SOL_SOCKET, SO_ATTACH_FILTER, &fp, sizeof fp) != 0) {
    if (error) *error = "LCM receive on " + url_.text + ": " + Errno("SO_ATTACH_FILTER");
    return false;
  }
  return true;
}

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
