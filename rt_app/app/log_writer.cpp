#include "rt_app/app/log_writer.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include <svoc_lcm/telemetry_batch_t.hpp>

#include "rt_app/app/lcm_log_format.hpp"
#include "rt_app/runtime/monotonic.hpp"

namespace svoc::app {

std::size_t TelemetryLogSlotBytes() {
  const svoc_lcm::telemetry_batch_t probe{};
  return static_cast<std::size_t>(probe.getEncodedSize()) + 64;
}

LogWriter::LogWriter(std::size_t slots, std::size_t slot_bytes)
    : n_slots_(slots < 2 ? 2 : slots), slot_bytes_(slot_bytes), slots_(n_slots_),
      storage_(new std::uint8_t[n_slots_ * slot_bytes]()) {
  for (std::size_t i = 0; i < n_slots_; ++i) slots_[i].data = storage_.get() + i * slot_bytes_;
}

LogWriter::~LogWriter() { Close(); }

bool LogWriter::Open(const std::string& path, std::string* error) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    if (error) *error = path + ": cannot write the LCM log (" + std::strerror(errno) + ")";
    return false;
  }
  good_bytes_ = 0;
  stop_ = false;
  thread_ = std::thread([this] { Loop(); });
  return true;
}

void LogWriter::Close(int drain_timeout_ms) {
  if (thread_.joinable()) {
    drain_deadline_ns_ = rt::MonotonicNs() + static_cast<std::int64_t>(drain_timeout_ms) * 1'000'000;
    stop_ = true;
    thread_.join();
  }
  if (fd_ >= 0) {
    // Written-back errors (EIO) show only here; a pipe or device has nothing to sync (EINVAL).
    if (::fsync(fd_) != 0 && errno != EINVAL && errno != EROFS) errors_.fetch_add(1, std::memory_order_relaxed);
    if (::close(fd_) != 0) errors_.fetch_add(1, std::memory_order_relaxed);
    fd_ = -1;
  }
}

LogWriter::Slot* LogWriter::Claim() noexcept {
  const std::uint64_t h = head_.load(std::memory_order_relaxed);
  if (h - tail_.load(std::memory_order_acquire) >= n_slots_) {
    dropped_full_.fetch_add(1, std::memory_order_relaxed);
    return nullptr;
  }
  return &slots_[h % n_slots_];
}

void LogWriter::Publish() noexcept { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

void LogWriter::Loop() {
  pthread_setname_np(pthread_self(), "svoc-rt-log");
  for (;;) {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    const bool empty = t == head_.load(std::memory_order_acquire);
    if (empty) {
      if (stop_.load()) break;
      const timespec pause{0, 1'000'000};  // 1 ms: the log is 1000 batches/s
      nanosleep(&pause, nullptr);
      continue;
    }
    if (stop_.load() && rt::MonotonicNs() > drain_deadline_ns_.load()) {
      // Stuck disk at shutdown: count what is left instead of hanging.
      const std::uint64_t left = head_.load(std::memory_order_acquire) - t;
      dropped_write_.fetch_add(left, std::memory_order_relaxed);
      tail_.store(t + left, std::memory_order_release);
      break;
    }
    if (WriteEvent(slots_[t % n_slots_])) {
      ++eventnum_;
      written_.fetch_add(1, std::memory_order_relaxed);
    } else {
      dropped_write_.fetch_add(1, std::memory_order_relaxed);
    }
    tail_.store(t + 1, std::memory_order_release);
  }
}

bool LogWriter::WriteEvent(const Slot& s) noexcept {
  if (stopped_.load(std::memory_order_relaxed)) return false;
  std::uint8_t header[kLcmLogHeaderBytes];
  const auto ch_len = static_cast<std::int32_t>(std::strlen(s.channel));
  EncodeEventHeader(header, eventnum_, s.utime, ch_len, s.len);
  const iovec parts[3] = {{header, sizeof header},
                          {const_cast<char*>(s.channel), static_cast<std::size_t>(ch_len)},
                          {s.data, static_cast<std::size_t>(s.len)}};
  const std::size_t total = sizeof header + parts[1].iov_len + parts[2].iov_len;
  std::size_t done = 0;
  while (done < total) {  // a short write goes on from where it stopped
    iovec v[3];
    int n = 0;
    std::size_t skip = done;
    for (const iovec& p : parts) {
      if (skip >= p.iov_len) {
        skip -= p.iov_len;
        continue;
      }
      v[n++] = {static_cast<std::uint8_t*>(p.iov_base) + skip, p.iov_len - skip};
      skip = 0;
    }
    const ssize_t w = ::writev(fd_, v, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) break;
    done += static_cast<std::size_t>(w);
  }
  if (done == total) {
    good_bytes_ += total;
    return true;
  }
  errors_.fetch_add(1, std::memory_order_relaxed);
  if (done > 0) {
    // Part of the event reached the file: cut it back to the last whole event, or stop writing.
    if (::ftruncate(fd_, static_cast<off_t>(good_bytes_)) == 0 &&
        ::lseek(fd_, static_cast<off_t>(good_bytes_), SEEK_SET) == static_cast<off_t>(good_bytes_)) {
      cut_back_.fetch_add(1, std::memory_order_relaxed);
    } else {
      stopped_.store(true, std::memory_order_relaxed);
    }
  }
  return false;
}

LogWriterStats LogWriter::stats() const noexcept {
  LogWriterStats s;
  s.written = written_.load(std::memory_order_relaxed);
  s.dropped_full = dropped_full_.load(std::memory_order_relaxed);
  s.dropped_write = dropped_write_.load(std::memory_order_relaxed);
  s.errors = errors_.load(std::memory_order_relaxed);
  s.cut_back = cut_back_.load(std::memory_order_relaxed);
  s.stopped = stopped_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace svoc::app
