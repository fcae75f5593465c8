#include "io_drivers/serial/serial_frontend.hpp"

#include "rt_app/runtime/monotonic.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace svoc::io {

SerialFrontEnd::SerialFrontEnd(SerialFrontEndConfig cfg) : cfg_(std::move(cfg)),
      session_(board::HostSessionConfig{cfg_.mode, cfg_.heartbeat_period_s, 0.0, cfg_.sample_period_s}) {}

bool SerialFrontEnd::Open(std::string* error) {
  if (cfg_.enforce_budget) {
    board::BusConfig bus{board::LinkKind::kSerial, static_cast<double>(cfg_.baud), 0.0, cfg_.max_load, 10};
    const board::BudgetReport r = board::ComputeBudget(bus, 1.0 / cfg_.sample_period_s);
    if (!r.ok) {
      if (error) *error = r.message;
      return false;
    }
  }
  const bool ok = cfg_.adopt_fd >= 0 ? port_.Adopt(cfg_.adopt_fd, cfg_.baud, error)
                                     : port_.Open(cfg_.device, cfg_.baud, error);
  if (!ok) return false;
  session_.Start(rt::MonotonicNs());
  link_state_ = 0;
  stop_helper_ = false;
  if (cfg_.reopen_period_s > 0 && !cfg_.device.empty() && cfg_.adopt_fd < 0) {
    helper_ = std::thread([this] { ReopenLoop(); });
  }
  return true;
}

void SerialFrontEnd::Close() {
  stop_helper_ = true;
  if (helper_.joinable()) helper_.join();
  port_.Close();
}

void SerialFrontEnd::ReopenLoop() {
  const auto ns = static_cast<long>(cfg_.reopen_period_s * 1e9);
  const timespec pause{static_cast<time_t>(ns / 1000000000), ns % 1000000000};
  while (!stop_helper_.load()) {
    nanosleep(&pause, nullptr);
    if (link_state_.load(std::memory_order_acquire) != 1) continue;
    port_.Close();  // the hung-up descriptor (the RT thread no longer touches port_)
    std::string err;
    if (port_.Open(cfg_.device, cfg_.baud, &err)) link_state_.store(2, std::memory_order_release);
  }
}

void SerialFrontEnd::OnHangup() noexcept {
  if (link_state_.load(std::memory_order_relaxed) != 0) return;
  ++link_.hangups;
  link_.down = true;
  txq_n_ = 0;  // bytes for the old cable are not sent on the new one
  link_state_.store(1, std::memory_order_release);
}

bool SerialFrontEnd::LinkUp() noexcept {
  const int st = link_state_.load(std::memory_order_acquire);
  if (st == 0) return true;
  if (st == 1) return false;
  link_state_.store(0, std::memory_order_relaxed);
  ++link_.reopens;
  link_.down = false;
  return true;
}

void SerialFrontEnd::Drain() noexcept {
  std::array<std::uint8_t, 512> buf;
  board::Decoded d;
  if (!LinkUp()) return;
  for (;;) {
    const long n = port_.Read(buf.data(), buf.size());
    if (n < 0) OnHangup();  // EIO: the other end hung up (EAGAIN / EINTR read as 0)
    if (n <= 0) break;
    const std::int64_t now = rt::MonotonicNs();
    for (long i = 0; i < n; ++i) {
      const board::DecodeResult r = dec_.Push(buf[static_cast<std::size_t>(i)], &d);
      if (r == board::DecodeResult::kPartial) continue;
      if (r != board::DecodeResult::kOk) {
        session_.OnRejected();
        continue;
      }
      session_.OnFrame(d, now);
    }
    if (static_cast<std::size_t>(n) < buf.size()) break;
  }
  link_.rx = dec_.stats();
  static_cast<board::HostLinkRx&>(link_) = session_.rx();
}

bool SerialFrontEnd::Read(Measurement* m) noexcept {
  Drain();
  return session_.TakeMeasurement(m);
}

bool SerialFrontEnd::WaitReadable(std::int64_t timeout_ns) noexcept {
  return rt::PollUntil(
      timeout_ns, [this] { Drain(); }, [this] { return session_.has_measurement(); },
      [this](std::int64_t left) {
        if (link_state_.load(std::memory_order_relaxed) == 0) {
          if (port_.WaitEvents(left) & (POLLHUP | POLLERR)) OnHangup();
        } else {  // down: a hung-up tty polls readable at once; sleep instead of spinning
          const std::int64_t ns = std::min<std::int64_t>(left, 2000000);
          const timespec pause{0, static_cast<long>(ns)};
          nanosleep(&pause, nullptr);
        }
      });
}

void SerialFrontEnd::FlushPending() noexcept {
  if (txq_n_ == 0) return;
  const long w = port_.Write(txq_.data(), txq_n_);
  if (w < 0) OnHangup();
  if (w <= 0) return;
  const std::size_t done = static_cast<std::size_t>(w);
  std::memmove(txq_.data(), txq_.data() + done, txq_n_ - done);
  txq_n_ -= done;
}

bool SerialFrontEnd::Send(const std::uint8_t* p, std::size_t n) noexcept {
  if (!LinkUp()) return false;  // the cable is pulled
  FlushPending();
  if (!LinkUp()) return false;
  std::size_t done = 0;
  if (txq_n_ == 0) {
    const long w = port_.Write(p, n);
    if (w < 0) {
      OnHangup();
      return false;
    }
    if (w > 0) done = static_cast<std::size_t>(w);
    if (done == n) return true;
  }
  if (txq_n_ + (n - done) > txq_.size()) {
    // Output queue full: drop the whole frame (never send half a frame).
    if (done > 0) {
      // Part of the frame went out: the receiver's CRC rejects it; resync on the next delimiter.
      const std::uint8_t delim = 0;
      port_.Write(&delim, 1);
    }
    return false;
  }
  if (done > 0) ++link_.tx_partial;
  std::memcpy(txq_.data() + txq_n_, p + done, n - done);
  txq_n_ += n - done;
  return true;
}

bool SerialFrontEnd::Write(const Command& c) noexcept {
  std::array<std::uint8_t, board::kSerialMaxWireBytes> w;
  const board::HostTx tx = session_.OnCommand(c, rt::MonotonicNs(), dec_.stats().rejected());
  if (tx.heartbeat) session_.OnHeartbeatSent(Send(w.data(), enc_.EncodeHeartbeat(tx.hb, false, w.data())));
  const bool ok = Send(w.data(), enc_.EncodeCommand(tx.cmd, w.data()));
  session_.OnCommandSent(ok);
  link_.tx = enc_.stats();
  return ok;
}

}  // namespace svoc::io
