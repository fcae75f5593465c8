#include "app/log_writer.hpp"

#include <pthread.h>

#include <cerrno>
#include <cstring>
#include <cstdio>
#include <stdio_ext.h>
#include <ctime>

#include <lcm/eventlog.h>

#include "runtime/monotonic.hpp"

namespace svoc::app {

LogWriter::LogWriter(std::size_t slots, std::size_t slot_bytes)
    : n_slots_(slots < 2 ? 2 : slots), slot_bytes_(slot_bytes), slots_(n_slots_),
      storage_(new std::uint8_t[n_slots_ * slot_bytes]()) {
  for (std::size_t i = 0; i < n_slots_; ++i) slots_[i].data = storage_.get() + i * slot_bytes_;
}

LogWriter::~LogWriter() { Close(); }

bool LogWriter::Open(const std::string& path, std::string* error) {
  log_ = lcm_eventlog_create(path.c_str(), "w");
  if (!log_) {
    if (error) *error = path + ": cannot write the LCM log (" + std::strerror(errno) + ")";
    return false;
  }
  // Flushed after every event (one write(2) per event, ~1000/s), so a failed write is charged to
  // exactly the event it lost.
  std::setvbuf(log_->f, nullptr, _IOFBF, 1 << 16);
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
  if (log_) {
    // lcm_eventlog_destroy fcloses; a failed final flush (disk full) cannot be seen through it, so
    // flush first and count.
    if (std::fflush(log_->f) != 0) errors_.fetch_add(1, std::memory_order_relaxed);
    lcm_eventlog_destroy(log_);
    log_ = nullptr;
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
    Slot& s = slots_[t % n_slots_];
    lcm_eventlog_event_t ev{};
    ev.eventnum = eventnum_;
    ev.timestamp = s.utime;
    ev.channellen = static_cast<std::int32_t>(std::strlen(s.channel));
    ev.datalen = s.len;
    ev.channel = s.channel;
    ev.data = s.data;
    if (lcm_eventlog_write_event(log_, &ev) == 0 && std::fflush(log_->f) == 0) {
      ++eventnum_;
      written_.fetch_add(1, std::memory_order_relaxed);
    } else {
      dropped_write_.fetch_add(1, std::memory_order_relaxed);
      errors_.fetch_add(1, std::memory_order_relaxed);
      __fpurge(log_->f);       // drop what the failed write left in the buffer (not retried later)
      std::clearerr(log_->f);  // try the next event: a disk that frees up resumes the log
    }
    tail_.store(t + 1, std::memory_order_release);
  }
}

LogWriterStats LogWriter::stats() const noexcept {
  LogWriterStats s;
  s.written = written_.load(std::memory_order_relaxed);
  s.dropped_full = dropped_full_.load(std::memory_order_relaxed);
  s.dropped_write = dropped_write_.load(std::memory_order_relaxed);
  s.errors = errors_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace svoc::app
