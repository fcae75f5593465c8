#include "io_drivers/lcm/lcm_frontend.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "io_drivers/lcm/lcm_codec.hpp"
#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"
#include "rt_app/runtime/process_setup.hpp"

namespace svoc::io {
namespace {
void Signal(int efd) noexcept {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(efd, &one, sizeof(one));
}
void Drain(int efd) noexcept {
  std::uint64_t v;
  [[maybe_unused]] const ssize_t n = ::read(efd, &v, sizeof(v));
}
}  // namespace

LcmFrontEnd::LcmFrontEnd(LcmFrontEndOptions o) : opt_(std::move(o)) {}
LcmFrontEnd::~LcmFrontEnd() { Close(); }

bool LcmFrontEnd::Open(std::string* error) {
  LcmUrl url;
  std::string why;
  if (!ParseLcmUrl(opt_.url, &url, &why) || !url.network()) {
    if (error) *error = "LCM: \"" + opt_.url + "\": " + (why.empty() ? "the control bus must be a udpm:// bus" : why);
    return false;
  }
  sender_ = std::make_unique<UdpmSender>(url);
  receiver_ = std::make_unique<UdpmReceiver>(url);
  if (!sender_->Open(error) || !receiver_->Open(error)) {
    sender_.reset();
    receiver_.reset();
    return false;
  }
  if (!opt_.drop_in_kernel.empty() && !receiver_->DropInKernel(opt_.drop_in_kernel, error)) {
    sender_.reset();
    receiver_.reset();
    return false;
  }
  receiver_->Subscribe(opt_.measurement_channel,
                       [this](const std::uint8_t* d, std::size_t n, std::string_view) { OnMeasurement(d, n); });
  if (opt_.inline_io) return true;
  rx_efd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  tx_efd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (rx_efd_ < 0 || tx_efd_ < 0) {
    if (error) *error = std::string("eventfd: ") + std::strerror(errno);
    Close();
    return false;
  }
  stop_ = false;
  io_ = std::thread([this] { IoLoop(); });
  return true;
}

void LcmFrontEnd::Close() {
  if (io_.joinable()) {
    stop_ = true;
    Signal(tx_efd_);
    io_.join();
  }
  sender_.reset();
  receiver_.reset();
  if (rx_efd_ >= 0) ::close(rx_efd_);
  if (tx_efd_ >= 0) ::close(tx_efd_);
  rx_efd_ = tx_efd_ = -1;
}

void LcmFrontEnd::IoLoop() {
  rt::RtSetupOptions so;
  so.lock_memory = false;
  so.fifo_priority = opt_.io_fifo_priority;
  so.cpus = opt_.io_cpus;
  io_degraded_ = rt::SetupThread(so, "svoc-rt lcm i/o thread").degraded;
  pollfd fds[2] = {{receiver_->fd(), POLLIN, 0}, {tx_efd_, POLLIN, 0}};
  while (!stop_.load()) {
    const int n = ::poll(fds, 2, 100);
    if (n < 0 && errno != EINTR) break;
    if (n <= 0) continue;
    if (fds[1].revents & POLLIN) {
      Drain(tx_efd_);
      PublishQueued();
    }
    if (fds[0].revents & POLLIN) receiver_->Poll();
  }
  PublishQueued();  // whatever the RT thread queued last
}

bool LcmFrontEnd::Send(const Command& c) noexcept {
  svoc_lcm::command_t msg;
  const double t_s = static_cast<std::int64_t>(c.sample) == last_rx_sample_ ? last_rx_t_s_ : -1.0;
  ToLcm(c, t_s, tx_seq_++, &msg);
  if (sender_->Publish(opt_.command_channel.c_str(), msg)) {
    tx_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  publish_errors_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

void LcmFrontEnd::PublishQueued() {
  TxItem it;
  while (tx_q_.TryPop(&it)) Send(it.c);
}

void LcmFrontEnd::OnMeasurement(const std::uint8_t* data, std::size_t size) {
  const std::int64_t now = rt::MonotonicNs();
  svoc_lcm::measurement_t msg{};
  Measurement m;
  if (msg.decode(data, 0, static_cast<int>(size)) < 0 || !FromLcm(msg, &m)) {
    decode_errors_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  rx_.fetch_add(1, std::memory_order_relaxed);
  if (last_rx_sample_ >= 0 && msg.sample != last_rx_sample_ && msg.sample != last_rx_sample_ + 1) {
    counter_gaps_.fetch_add(1, std::memory_order_relaxed);
  }
  last_rx_sample_ = msg.sample;
  last_rx_t_s_ = msg.t_s;
  m.rx_time_ns = now;
  rx_q_.TryPush(m);  // a full queue drops and counts
  if (!opt_.inline_io) Signal(rx_efd_);
}

bool LcmFrontEnd::Read(Measurement* m) noexcept {
  if (opt_.inline_io && receiver_) receiver_->Poll();
  if (!rx_q_.TryPop(m)) return false;
  while (rx_q_.TryPop(m)) ++superseded_;  // keep the newest
  return true;
}

bool LcmFrontEnd::Write(const Command& c) noexcept {
  if (opt_.inline_io) return sender_ && Send(c);
  if (!tx_q_.TryPush(TxItem{c})) return false;
  Signal(tx_efd_);
  return true;
}

// One wait loop for both modes. Inline: this (the RT) thread reads the socket itself, so it waits on
// the socket and polls it after every wake-up. Threaded: the LCM thread fills rx_q_ and signals the
// eventfd, which is drained after a wake-up. A failing ppoll (not EINTR) ends the wait.
bool LcmFrontEnd::WaitReadable(std::int64_t timeout_ns) noexcept {
  if (!rx_q_.empty()) return true;
  const bool inline_io = opt_.inline_io;
  if (inline_io && !receiver_) return false;
  const std::int64_t deadline = rt::MonotonicNs() + timeout_ns;
  pollfd fd{inline_io ? receiver_->fd() : rx_efd_, POLLIN, 0};
  for (;;) {
    if (inline_io) receiver_->Poll();
    if (!rx_q_.empty()) return true;
    const std::int64_t left = deadline - rt::MonotonicNs();
    if (left <= 0) return false;
    timespec ts{static_cast<time_t>(left / 1'000'000'000), static_cast<long>(left % 1'000'000'000)};
    const int n = ::ppoll(&fd, 1, &ts, nullptr);
    if (n < 0 && errno != EINTR) return false;
    if (n > 0 && !inline_io) Drain(rx_efd_);
  }
}

const FrontEndStats& LcmFrontEnd::stats() const noexcept {
  snapshot_.rx = rx_.load(std::memory_order_relaxed);
  snapshot_.tx = tx_.load(std::memory_order_relaxed);
  snapshot_.rx_dropped = rx_q_.dropped() + superseded_;
  snapshot_.tx_dropped = tx_q_.dropped() + publish_errors_.load(std::memory_order_relaxed);
  snapshot_.decode_errors = decode_errors_.load(std::memory_order_relaxed);
  snapshot_.counter_gaps = counter_gaps_.load(std::memory_order_relaxed);
  if (receiver_) {
    const UdpmReceiverStats r = receiver_->stats();
    snapshot_.fragments_dropped = r.fragments_dropped;
    snapshot_.decode_errors += r.malformed;
  }
  return snapshot_;
}

}  // namespace svoc::io
