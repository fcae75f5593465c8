#include "tests/support/faulty_link.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "io_drivers/board/serial_codec.hpp"
#include "io_drivers/serial/serial_port.hpp"

namespace svoc::test {

namespace {

std::int64_t NowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint8_t CanKind(std::uint32_t id) {
  if (id >= 0x110 && id <= 0x113) return fkind::kMeas;
  if (id == 0x120) return fkind::kMeas;
  if (id == 0x100 || id == 0x102) return fkind::kCmdVref;
  if (id == 0x101 || id == 0x103) return fkind::kCmdMod;
  if (id == 0x090) return fkind::kCtrlHb;
  if (id == 0x091) return fkind::kBoardHb;
  if (id == 0x080) return fkind::kFault;
  return fkind::kOther;
}

}  // namespace

const char* ActionName(FaultAction a) {
  switch (a) {
    case FaultAction::kForward: return "forward";
    case FaultAction::kDrop: return "drop";
    case FaultAction::kCorrupt: return "corrupt";
    case FaultAction::kDuplicate: return "duplicate";
    case FaultAction::kDelay: return "delay";
    case FaultAction::kStale: return "stale";
  }
  return "?";
}

double Uniform01(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  const std::uint64_t h = SplitMix(SplitMix(SplitMix(seed ^ 0x5EEDull) ^ a) ^ (b << 8)) ^ c;
  return static_cast<double>(SplitMix(h) >> 11) * (1.0 / 9007199254740992.0);
}

FaultAction Decide(const FaultConfig& cfg, LinkDir dir, std::uint8_t kind, std::uint64_t index) {
  const DirFaults& f = cfg.dir[static_cast<int>(dir)];
  if (!(f.kinds & fkind::Bit(kind))) return FaultAction::kForward;
  if (f.burst_first >= 0 && index >= static_cast<std::uint64_t>(f.burst_first) &&
      index < static_cast<std::uint64_t>(f.burst_first + f.burst_len)) {
    return f.burst_action;
  }
  const double u = Uniform01(cfg.seed, static_cast<std::uint64_t>(dir), kind, index);
  double edge = f.drop;
  if (u < edge) return FaultAction::kDrop;
  if (u < (edge += f.corrupt)) return FaultAction::kCorrupt;
  if (u < (edge += f.duplicate)) return FaultAction::kDuplicate;
  if (u < (edge += f.delay)) return FaultAction::kDelay;
  if (u < (edge += f.stale)) return FaultAction::kStale;
  return FaultAction::kForward;
}

// ---- base ----

FaultProxyBase::~FaultProxyBase() = default;

void FaultProxyBase::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

DirCounts FaultProxyBase::counts(LinkDir d) const {
  std::lock_guard<std::mutex> l(mu_);
  return counts_[static_cast<int>(d)];
}

std::vector<FaultEvent> FaultProxyBase::events() const {
  std::lock_guard<std::mutex> l(mu_);
  return events_;
}

void FaultProxyBase::Record(const FaultEvent& e) { events_.push_back(e); }

std::int64_t FaultProxyBase::last_ok_index(LinkDir d, std::uint8_t kind) const {
  std::lock_guard<std::mutex> l(mu_);
  return last_ok_[static_cast<int>(d)][kind & 0x0F];
}

// ---- serial ----

SerialFaultProxy::SerialFaultProxy(FaultConfig cfg, std::string ctrl_link) : link_(std::move(ctrl_link)) {
  cfg_ = cfg;
}

SerialFaultProxy::~SerialFaultProxy() {
  Stop();
  for (int fd : {ctrl_master_, ctrl_slave_keep_, board_master_, board_slave_}) {
    if (fd >= 0) ::close(fd);
  }
}

bool SerialFaultProxy::OpenCtrlPair(std::string* error) {
  const int m = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  if (m < 0 || grantpt(m) != 0 || unlockpt(m) != 0) {
    if (error) *error = std::string("posix_openpt: ") + std::strerror(errno);
    return false;
  }
  const std::string slave = ptsname(m);
  const int s = ::open(slave.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  std::uint32_t actual = 0;
  bool bother = false;
  if (s < 0 || !io::SerialPort::ConfigureRaw(s, 5000000, &actual, &bother, error)) return false;
  // Atomically (re)point the link at the new slave.
  const std::string tmp = link_ + ".new";
  std::filesystem::remove(tmp);
  std::filesystem::create_symlink(slave, tmp);
  std::filesystem::rename(tmp, link_);
  ctrl_master_ = m;
  ctrl_slave_keep_ = s;
  return true;
}

bool SerialFaultProxy::Start(std::string* error) {
  if (!OpenCtrlPair(error)) return false;
  board_master_ = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (board_master_ < 0 || grantpt(board_master_) != 0 || unlockpt(board_master_) != 0) {
    if (error) *error = "posix_openpt (board side)";
    return false;
  }
  board_slave_ = ::open(ptsname(board_master_), O_RDWR | O_NOCTTY | O_CLOEXEC | O_NONBLOCK);
  std::uint32_t actual = 0;
  bool bother = false;
  if (board_slave_ < 0 || !io::SerialPort::ConfigureRaw(board_slave_, 5000000, &actual, &bother, error)) return false;
  thread_ = std::thread([this] { Run(); });
  return true;
}

void SerialFaultProxy::CloseBoardFdCopy() {
  if (board_master_ >= 0) ::close(board_master_);
  board_master_ = -1;
}

void SerialFaultProxy::Unplug() {
  done_ = 0;
  request_ = 1;
  while (done_.load() == 0) usleep(200);
}

bool SerialFaultProxy::Plug() {
  done_ = 0;
  request_ = 2;
  while (done_.load() == 0) usleep(200);
  return plug_ok_;
}

void SerialFaultProxy::Emit(int d, const std::uint8_t* p, std::size_t n) {
  const int fd = d == 0 ? board_slave_ : ctrl_master_;
  if (fd < 0) return;
  const std::int64_t end = NowNs() + 200000000;
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w > 0) {
      p += w;
      n -= static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno != EAGAIN && errno != EINTR) return;
    if (NowNs() > end) return;
    usleep(50);
  }
}

void SerialFaultProxy::ReleaseDue(int d, bool by_count) {
  auto& q = delayed_[d];
  const std::int64_t now = NowNs();
  for (auto it = q.begin(); it != q.end();) {
    const bool due = it->release_ns > 0 ? now >= it->release_ns : (by_count && forwarded_frames_[d] >= it->release_after);
    if (due) {
      Emit(d, it->bytes.data(), it->bytes.size());
      it = q.erase(it);
    } else {
      ++it;
    }
  }
}

void SerialFaultProxy::OnFrame(int d, std::vector<std::uint8_t>& frame) {
  // frame = COBS body + 0x00.
  std::array<std::uint8_t, 64> raw{};
  std::size_t raw_n = 0;
  std::uint8_t kind = fkind::kOther;
  std::int64_t sample = -1;
  const bool decoded = frame.size() >= 2 && frame.size() <= 40 &&
                       board::CobsDecode(frame.data(), frame.size() - 1, raw.data(), raw.size(), &raw_n) && raw_n >= 3;
  if (decoded) {
    kind = raw[0] >> 4;
    if (kind == fkind::kMeas && raw_n == board::kSerialMeasRawBytes) sample = raw[15] | (raw[16] << 8);
    if ((kind == fkind::kCmdVref || kind == fkind::kCmdMod) && raw_n == board::kSerialCmdRawBytes) {
      sample = raw[8] | (raw[9] << 8);
    }
  }
  std::lock_guard<std::mutex> l(mu_);
  DirCounts& c = counts_[d];
  ++c.frames;
  if (frame.size() == 1) {  // an idle delimiter
    Emit(d, frame.data(), 1);
    return;
  }
  if (d == 1 && unplugged_) {
    ++c.unplugged;
    return;
  }
  const std::uint64_t index = kind_index_[d][kind & 0x0F]++;
  FaultAction a = Decide(cfg_, static_cast<LinkDir>(d), kind, index);
  if (a == FaultAction::kStale && !(kind == fkind::kMeas && sample >= 0 && last_meas_sample_ >= 0)) a = FaultAction::kForward;
  if (kind == fkind::kMeas && sample >= 0 && a != FaultAction::kStale) last_meas_sample_ = sample;
  if (a != FaultAction::kForward) Record({static_cast<LinkDir>(d), kind, index, a, sample});
  if (a == FaultAction::kForward || a == FaultAction::kDuplicate || a == FaultAction::kStale) {
    last_ok_[d][kind & 0x0F] = static_cast<std::int64_t>(index);
  }
  // Raw byte flips (not frame aware) on top of the frame action.
  const DirFaults& f = cfg_.dir[d];
  const bool eligible = (f.kinds & fkind::Bit(kind)) != 0;  // delay-by-frames counts these only
  auto raw_flips = [&](std::vector<std::uint8_t>& bytes) {
    if (f.byte_flip <= 0) return;
    bool any = false;
    for (auto& b : bytes) {
      const std::uint64_t bi = byte_index_[d]++;
      if (Uniform01(cfg_.seed, 100 + static_cast<std::uint64_t>(d), 0, bi) < f.byte_flip) {
        b ^= static_cast<std::uint8_t>(1u << (SplitMix(cfg_.seed ^ bi ^ 0xB17) % 8));
        ++c.byte_flips;
        any = true;
      }
    }
    if (any) ++c.byte_flip_frames;
  };
  switch (a) {
    case FaultAction::kDrop:
      ++c.dropped;
      break;
    case FaultAction::kCorrupt: {
      // One bit flip inside the COBS body, never producing a 0x00 (that would split the frame: the
      // byte-stream mode covers it), so exactly this one frame is damaged.
      const std::uint64_t h = SplitMix(cfg_.seed ^ (index << 4) ^ static_cast<std::uint64_t>(d) ^ 0xC0);
      const std::size_t pos = h % (frame.size() - 1);
      int bit = static_cast<int>((h >> 20) % 8);
      if ((frame[pos] ^ (1u << bit)) == 0) bit = (bit + 1) % 8;
      frame[pos] = static_cast<std::uint8_t>(frame[pos] ^ (1u << bit));
      ++c.corrupted;
      raw_flips(frame);
      Emit(d, frame.data(), frame.size());
      ++c.forwarded;
      if (eligible) ++forwarded_frames_[d];
      break;
    }
    case FaultAction::kDuplicate:
      raw_flips(frame);
      Emit(d, frame.data(), frame.size());
      Emit(d, frame.data(), frame.size());
      ++c.duplicated;
      c.forwarded += 2;
      if (eligible) forwarded_frames_[d] += 1;
      break;
    case FaultAction::kDelay: {
      Pending p;
      p.bytes = frame;
      if (f.delay_us > 0) p.release_ns = NowNs() + f.delay_us * 1000;
      p.release_after = forwarded_frames_[d] + static_cast<std::uint64_t>(f.delay_frames);
      delayed_[d].push_back(std::move(p));
      ++c.delayed;
      break;
    }
    case FaultAction::kStale: {
      raw[15] = static_cast<std::uint8_t>(last_meas_sample_);
      raw[16] = static_cast<std::uint8_t>(last_meas_sample_ >> 8);
      const std::uint16_t crc = board::Crc16CcittFalse(raw.data(), raw_n - 2);
      raw[raw_n - 2] = static_cast<std::uint8_t>(crc >> 8);
      raw[raw_n - 1] = static_cast<std::uint8_t>(crc);
      std::array<std::uint8_t, 64> enc{};
      const std::size_t n = board::CobsEncode(raw.data(), raw_n, enc.data());
      enc[n] = 0;
      Emit(d, enc.data(), n + 1);
      ++c.staled;
      ++c.forwarded;
      if (eligible) ++forwarded_frames_[d];
      break;
    }
    case FaultAction::kForward:
      raw_flips(frame);
      Emit(d, frame.data(), frame.size());
      ++c.forwarded;
      if (eligible) ++forwarded_frames_[d];
      break;
  }
  ReleaseDue(d, true);
}

void SerialFaultProxy::Run() {
  std::array<std::uint8_t, 1024> buf;
  while (!stop_) {
    const int req = request_.exchange(0);
    if (req == 1) {
      std::lock_guard<std::mutex> l(mu_);
      if (ctrl_master_ >= 0) ::close(ctrl_master_);
      if (ctrl_slave_keep_ >= 0) ::close(ctrl_slave_keep_);
      ctrl_master_ = ctrl_slave_keep_ = -1;
      acc_[0].clear();
      unplugged_ = true;
      done_ = 1;
    } else if (req == 2) {
      std::string err;
      plug_ok_ = OpenCtrlPair(&err);
      if (!plug_ok_) std::fprintf(stderr, "SerialFaultProxy::Plug: %s\n", err.c_str());
      acc_[1].clear();  // the board-side frame in progress belongs to the pulled cable
      unplugged_ = false;
      ++plugs_;
      done_ = 1;
    }
    pollfd p[2] = {{ctrl_master_, POLLIN, 0}, {board_slave_, POLLIN, 0}};
    ::poll(p, 2, 1);
    for (int d = 0; d < 2; ++d) {
      {
        std::lock_guard<std::mutex> l(mu_);
        ReleaseDue(d, false);
      }
      const int fd = d == 0 ? ctrl_master_ : board_slave_;
      if (fd < 0 || !(p[d].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      for (;;) {
        const ssize_t n = ::read(fd, buf.data(), buf.size());
        if (n <= 0) break;
        {
          std::lock_guard<std::mutex> l(mu_);
          counts_[d].bytes += static_cast<std::uint64_t>(n);
        }
        for (ssize_t i = 0; i < n; ++i) {
          acc_[d].push_back(buf[static_cast<std::size_t>(i)]);
          if (buf[static_cast<std::size_t>(i)] == 0) {
            OnFrame(d, acc_[d]);
            acc_[d].clear();
          } else if (acc_[d].size() > 256) {
            acc_[d].clear();  // garbage without a delimiter
          }
        }
        if (n < static_cast<ssize_t>(buf.size())) break;
      }
    }
  }
}

// ---- CAN ----

CanFaultGateway::CanFaultGateway(FaultConfig cfg, std::string ctrl_if, std::string board_if) {
  cfg_ = cfg;
  ifs_[0] = std::move(ctrl_if);
  ifs_[1] = std::move(board_if);
}

CanFaultGateway::~CanFaultGateway() {
  Stop();
  for (int s : sock_) {
    if (s >= 0) ::close(s);
  }
}

namespace {
int OpenCanRaw(const std::string& ifname, std::string* error) {
  const int s = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    if (error) *error = "socket(PF_CAN)";
    return -1;
  }
  const int on = 1;
  setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on);
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(if_nametoindex(ifname.c_str()));
  if (a.can_ifindex == 0 || bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    if (error) *error = "bind " + ifname + ": " + std::strerror(errno);
    ::close(s);
    return -1;
  }
  return s;
}
}  // namespace

bool CanFaultGateway::Start(std::string* error) {
  for (int k = 0; k < 2; ++k) {
    sock_[k] = OpenCanRaw(ifs_[k], error);
    if (sock_[k] < 0) return false;
  }
  thread_ = std::thread([this] { Run(); });
  return true;
}

bool CanFaultGateway::InjectError(const std::string& ifname, std::uint32_t id_bits, const std::uint8_t data[8]) {
  std::string err;
  const int s = OpenCanRaw(ifname, &err);
  if (s < 0) return false;
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | id_bits;
  f.len = CAN_ERR_DLC;
  std::memcpy(f.data, data, 8);
  const bool ok = ::write(s, &f, sizeof f) == static_cast<ssize_t>(sizeof f);
  ::close(s);
  return ok;
}

void CanFaultGateway::Run() {
  canfd_frame f{};
  while (!stop_) {
    pollfd p[2] = {{sock_[0], POLLIN, 0}, {sock_[1], POLLIN, 0}};
    ::poll(p, 2, 1);
    const std::int64_t now = NowNs();
    for (int d = 0; d < 2; ++d) {
      const int out = sock_[1 - d];
      auto& q = delayed_[d];
      for (auto it = q.begin(); it != q.end();) {
        if (it->release_ns > 0 && now >= it->release_ns) {
          (void)!::write(out, it->frame, it->len);
          it = q.erase(it);
        } else {
          ++it;
        }
      }
      for (int k = 0; k < 256; ++k) {
        const ssize_t n = ::read(sock_[d], &f, sizeof f);
        if (n <= 0) break;  // EAGAIN, or ENETDOWN while the interface is down
        if (f.can_id & CAN_ERR_FLAG) continue;
        const std::uint32_t id = f.can_id & CAN_SFF_MASK;
        const std::uint8_t kind = CanKind(id);
        std::int64_t sample = -1;
        if (id == 0x120 && f.len >= 28) sample = f.data[24] | (f.data[25] << 8) | (f.data[26] << 16) | (static_cast<std::int64_t>(f.data[27]) << 24);
        if ((id == 0x102 || id == 0x103) && f.len >= 12) sample = f.data[8] | (f.data[9] << 8) | (f.data[10] << 16) | (static_cast<std::int64_t>(f.data[11]) << 24);
        if (id == 0x100 || id == 0x101) sample = f.data[6];
        std::lock_guard<std::mutex> l(mu_);
        DirCounts& c = counts_[d];
        ++c.frames;
        const std::uint64_t index = kind_index_[d][kind & 0x0F]++;
        FaultAction a = Decide(cfg_, static_cast<LinkDir>(d), kind, index);
        if (a == FaultAction::kStale && !(id == 0x120 && last_meas_sample_ >= 0)) a = FaultAction::kForward;
        if (id == 0x120 && a != FaultAction::kStale) last_meas_sample_ = sample;
        if (a != FaultAction::kForward) Record({static_cast<LinkDir>(d), kind, index, a, sample});
        if (a == FaultAction::kForward || a == FaultAction::kDuplicate || a == FaultAction::kStale) {
          last_ok_[d][kind & 0x0F] = static_cast<std::int64_t>(index);
        }
        const DirFaults& fc = cfg_.dir[d];
        const bool eligible = (fc.kinds & fkind::Bit(kind)) != 0;
        auto send = [&] { (void)!::write(out, &f, static_cast<std::size_t>(n)); };
        switch (a) {
          case FaultAction::kDrop:
            ++c.dropped;
            break;
          case FaultAction::kCorrupt: {
            // What a real bus does with a damaged frame: not delivered, an error frame on the bus.
            ++c.corrupted;
            std::uint8_t data[8] = {0, 0, CAN_ERR_PROT_FORM, CAN_ERR_PROT_LOC_CRC_SEQ, 0, 0, 0, 0};
            for (const auto& ifn : ifs_) c.error_frames += InjectError(ifn, CAN_ERR_PROT | CAN_ERR_BUSERROR, data) ? 1 : 0;
            break;
          }
          case FaultAction::kDuplicate:
            send();
            send();
            ++c.duplicated;
            c.forwarded += 2;
            if (eligible) ++forwarded_frames_[d];
            break;
          case FaultAction::kDelay: {
            Pending pd;
            std::memcpy(pd.frame, &f, static_cast<std::size_t>(n));
            pd.len = static_cast<std::size_t>(n);
            if (fc.delay_us > 0) pd.release_ns = now + fc.delay_us * 1000;
            pd.release_after = forwarded_frames_[d] + static_cast<std::uint64_t>(fc.delay_frames);
            q.push_back(pd);
            ++c.delayed;
            break;
          }
          case FaultAction::kStale:
            for (int b = 0; b < 4; ++b) f.data[24 + b] = static_cast<std::uint8_t>(last_meas_sample_ >> (8 * b));
            send();
            ++c.staled;
            ++c.forwarded;
            if (eligible) ++forwarded_frames_[d];
            break;
          case FaultAction::kForward:
            send();
            ++c.forwarded;
            if (eligible) ++forwarded_frames_[d];
            break;
        }
        for (auto it = q.begin(); it != q.end();) {
          if (it->release_ns == 0 && forwarded_frames_[d] >= it->release_after) {
            (void)!::write(out, it->frame, it->len);
            it = q.erase(it);
          } else {
            ++it;
          }
        }
      }
    }
  }
}

}  // namespace svoc::test
