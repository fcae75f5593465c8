#include "io_drivers/can/can_socket.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace svoc::io {

// can_errors.hpp mirrors linux/can/error.h without including it (it stays pure).
static_assert(canerr::kFlag == CAN_ERR_FLAG && canerr::kBusOff == CAN_ERR_BUSOFF && canerr::kCrtl == CAN_ERR_CRTL &&
              canerr::kRestarted == CAN_ERR_RESTARTED && canerr::kCnt == CAN_ERR_CNT && canerr::kProt == CAN_ERR_PROT &&
              canerr::kAck == CAN_ERR_ACK && canerr::kBusError == CAN_ERR_BUSERROR && canerr::kTrx == CAN_ERR_TRX &&
              canerr::kLostArb == CAN_ERR_LOSTARB && canerr::kTxTimeout == CAN_ERR_TX_TIMEOUT);
static_assert(canerr::kCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE && canerr::kCrtlTxPassive == CAN_ERR_CRTL_TX_PASSIVE &&
              canerr::kCrtlRxWarning == CAN_ERR_CRTL_RX_WARNING && canerr::kCrtlTxWarning == CAN_ERR_CRTL_TX_WARNING &&
              canerr::kCrtlActive == CAN_ERR_CRTL_ACTIVE && canerr::kCrtlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW);

namespace {

std::string Errno(const std::string& what) { return what + ": " + std::strerror(errno); }

std::int64_t ClockNs(clockid_t c) noexcept {
  timespec ts{};
  clock_gettime(c, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::int64_t TsNs(const timespec& ts) noexcept {
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace

bool CanSocket::Open(const CanSocketConfig& cfg, std::string* error) {
  Close();
  ifname_ = cfg.ifname;
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    if (error) *error = Errno("socket(PF_CAN, SOCK_RAW, CAN_RAW) (is the can_raw module available?)");
    return false;
  }
  auto fail = [&](const std::string& what) {
    if (error) *error = Errno(what);
    ::close(s);
    return false;
  };
  const unsigned ifindex = if_nametoindex(cfg.ifname.c_str());
  if (ifindex == 0) return fail("if_nametoindex " + cfg.ifname);
  if (cfg.fd) {
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, cfg.ifname.c_str(), IFNAMSIZ - 1);
    if (ioctl(s, SIOCGIFMTU, &ifr) != 0) return fail("SIOCGIFMTU " + cfg.ifname);
    if (ifr.ifr_mtu != CANFD_MTU) {
      errno = EPROTONOSUPPORT;
      return fail(cfg.ifname + " has mtu " + std::to_string(ifr.ifr_mtu) + ", CAN FD needs mtu 72");
    }
    const int on = 1;
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) return fail("CAN_RAW_FD_FRAMES");
  }
  if (!cfg.filters.empty()) {
    std::vector<can_filter> f;
    for (const CanFilter& x : cfg.filters) f.push_back(can_filter{x.id, x.mask});
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter))) != 0)
      return fail("CAN_RAW_FILTER");
  }
  if (cfg.error_frames) {
    const can_err_mask_t m = CAN_ERR_MASK;
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &m, sizeof m) != 0) return fail("CAN_RAW_ERR_FILTER");
  }
  const int lb = cfg.loopback ? 1 : 0;
  if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &lb, sizeof lb) != 0) return fail("CAN_RAW_LOOPBACK");
  const int on = 1;
  if (setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) return fail("SO_RXQ_OVFL");
  // Receive stamps: hardware where the driver has them, software otherwise. SO_TIMESTAMPNS as fallback.
  const int ts = SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE | SOF_TIMESTAMPING_RX_SOFTWARE |
                 SOF_TIMESTAMPING_SOFTWARE;
  if (setsockopt(s, SOL_SOCKET, SO_TIMESTAMPING, &ts, sizeof ts) != 0) {
    if (setsockopt(s, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) return fail("SO_TIMESTAMPNS");
  }
  if (cfg.rcvbuf_bytes > 0 && setsockopt(s, SOL_SOCKET, SO_RCVBUF, &cfg.rcvbuf_bytes, sizeof(int)) != 0)
    return fail("SO_RCVBUF");
  if (cfg.sndbuf_bytes > 0 && setsockopt(s, SOL_SOCKET, SO_SNDBUF, &cfg.sndbuf_bytes, sizeof(int)) != 0)
    return fail("SO_SNDBUF");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(ifindex);
  if (bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return fail("bind " + cfg.ifname);
  fd_ = s;
  fd_enabled_ = cfg.fd;
  down_ = false;
  last_ovfl_ = 0;
  return true;
}

void CanSocket::Close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

CanRxKind CanSocket::Receive(CanRxFrame* out) noexcept {
  canfd_frame cf{};
  iovec iov{&cf, sizeof cf};
  alignas(cmsghdr) char ctrl[CMSG_SPACE(sizeof(scm_timestamping)) + CMSG_SPACE(sizeof(timespec)) +
                             CMSG_SPACE(sizeof(std::uint32_t)) + 64];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = ctrl;
  msg.msg_controllen = sizeof ctrl;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return CanRxKind::kNone;
    if (errno == ENETDOWN || errno == ENXIO || errno == ENODEV) {
      if (!down_) ++stats_.iface_down_events;
      down_ = true;
      return CanRxKind::kDown;
    }
    ++stats_.rx_errors;
    return CanRxKind::kNone;
  }
  if (n != CAN_MTU && n != CANFD_MTU) {
    ++stats_.rx_errors;
    return CanRxKind::kNone;
  }
  down_ = false;
  // Control messages: stamps and the cumulative kernel drop counter.
  std::int64_t sw = 0, hw = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPING) {
      scm_timestamping t{};
      std::memcpy(&t, CMSG_DATA(c), sizeof t);
      sw = TsNs(t.ts[0]);
      hw = TsNs(t.ts[2]);
    } else if (c->cmsg_type == SO_TIMESTAMPNS) {
      timespec t{};
      std::memcpy(&t, CMSG_DATA(c), sizeof t);
      sw = TsNs(t);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t ovfl = 0;
      std::memcpy(&ovfl, CMSG_DATA(c), sizeof ovfl);
      stats_.kernel_drops += static_cast<std::uint32_t>(ovfl - last_ovfl_);
      last_ovfl_ = ovfl;
    }
  }
  // Stamps are CLOCK_REALTIME (software) or the device's clock (hardware, usually also system time):
  // move them to CLOCK_MONOTONIC with the current offset.
  const std::int64_t mono = ClockNs(CLOCK_MONOTONIC);
  const std::int64_t offset = ClockNs(CLOCK_REALTIME) - mono;
  out->hw_stamp = hw != 0;
  if (hw != 0) {
    ++stats_.hw_stamps;
    out->stamp_ns = hw - offset;
  } else if (sw != 0) {
    ++stats_.sw_stamps;
    out->stamp_ns = sw - offset;
  } else {
    out->stamp_ns = mono;
  }
  board::CanFrame& f = out->frame;
  f.fd = n == CANFD_MTU;
  f.brs = f.fd && (cf.flags & CANFD_BRS);
  f.len = cf.len > 64 ? 64 : cf.len;
  std::memcpy(f.data.data(), cf.data, f.len);
  if (cf.can_id & CAN_ERR_FLAG) {
    f.id = cf.can_id & CAN_ERR_MASK;
    out->error = DecodeCanError(cf.can_id, cf.data, cf.len);
    ++stats_.rx_error_frames;
    return CanRxKind::kError;
  }
  // Only SFF data frames belong to the protocol; EFF / RTR frames get an id the codec rejects.
  f.id = (cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) ? 0xFFFFFFFFu : (cf.can_id & CAN_SFF_MASK);
  ++stats_.rx_frames;
  return CanRxKind::kData;
}

bool CanSocket::Send(const board::CanFrame& f) noexcept {
  canfd_frame cf{};
  cf.can_id = f.id & CAN_SFF_MASK;
  cf.len = f.len;
  std::memcpy(cf.data, f.data.data(), f.len > 64 ? 64 : f.len);
  std::size_t mtu = CAN_MTU;
  if (f.fd) {
    if (!fd_enabled_) {
      ++stats_.tx_errors;
      return false;
    }
    mtu = CANFD_MTU;
    cf.flags = static_cast<std::uint8_t>(f.brs ? CANFD_BRS : 0);
  }
  const ssize_t w = ::send(fd_, &cf, mtu, MSG_DONTWAIT);
  if (w == static_cast<ssize_t>(mtu)) {
    ++stats_.tx_frames;
    down_ = false;
    return true;
  }
  if (w < 0) {
    switch (errno) {
      case ENOBUFS: ++stats_.tx_enobufs; break;
      case EAGAIN: ++stats_.tx_eagain; break;
      case ENETDOWN:
      case ENXIO:
      case ENODEV:
        if (!down_) ++stats_.iface_down_events;
        down_ = true;
        break;
      default: ++stats_.tx_errors; break;
    }
  } else {
    ++stats_.tx_errors;
  }
  return false;
}

bool CanSocket::WaitReadable(std::int64_t timeout_ns) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const timespec ts{static_cast<time_t>(timeout_ns / 1000000000), static_cast<long>(timeout_ns % 1000000000)};
  return ::ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & (POLLIN | POLLERR));
}

bool CanSocket::QueryInterfaceUp() const noexcept {
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname_.c_str(), IFNAMSIZ - 1);
  if (fd_ < 0 || ioctl(fd_, SIOCGIFFLAGS, &ifr) != 0) return false;
  return (ifr.ifr_flags & IFF_UP) && (ifr.ifr_flags & IFF_RUNNING);
}

}  // namespace svoc::io
