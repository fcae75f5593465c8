// LogWriter: svoc-rt --log. Writes LCM events (SVOC_TELEM_FULL batches, status) to an LCM log file on
// its OWN thread, so a slow or full disk never stalls the thread that publishes telemetry, and never
// the 20 kHz RT loop behind it.
//
//   service thread --Push (encode into a preallocated slot, never blocks)--> ring --> writer thread
//                                                                                  --> LCM log file
// Policy ("no data lost"): the ring holds `slots` events (config [rt] log_queue_batches, ~4 s of
// full-rate telemetry). When the disk is slower than the telemetry, the ring fills and the excess is
// DROPPED AND COUNTED (dropped_full); a failed write (ENOSPC, EIO) is counted (errors) and the event
// is lost (dropped_write); writing goes on with the next event, so a disk that frees up resumes the
// log. Nothing of this changes what the RT loop does.
// The file stays a valid LCM log (lcm_log_format.hpp): each event is one writev(2) of its header,
// channel and data; a write that fails part-way (ENOSPC after some bytes) is cut back with
// ftruncate(2) to the end of the last whole event, so the log never holds a partial event. Where
// that is impossible (a pipe or device), writing stops (`stopped`) and every later event is counted
// lost: a torn event would make the rest of the log unreadable.
// Threads: Push from exactly one producer thread; stats() from any thread. Push does not allocate.
// NOT real-time safe: Open / Close (allocate the ring, spawn / join the thread).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace svoc::app {

// One ring slot of svoc-rt's log: the largest event (a full telemetry batch) plus its channel name.
std::size_t TelemetryLogSlotBytes();

struct LogWriterStats {
  std::uint64_t written = 0;        // events written to the file
  std::uint64_t dropped_full = 0;   // ring full (disk slower than the telemetry)
  std::uint64_t dropped_write = 0;  // the write failed (disk full, I/O error)
  std::uint64_t errors = 0;         // failed writes (== dropped_write) plus a failed final sync / close
  std::uint64_t cut_back = 0;       // partial writes removed again (ftruncate to the last whole event)
  bool stopped = false;             // a partial write could not be removed: nothing more was written
  std::uint64_t dropped() const noexcept { return dropped_full + dropped_write; }
};

class LogWriter {
 public:
  // Allocates slots * slot_bytes (throws std::bad_alloc; check RingBytes against the machine first).
  LogWriter(std::size_t slots, std::size_t slot_bytes);
  static std::size_t RingBytes(std::size_t slots, std::size_t slot_bytes) noexcept { return slots * slot_bytes; }
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  bool Open(const std::string& path, std::string* error);
  // Drains what is queued (bounded by `drain_timeout_ms`: a stuck disk cannot hang the shutdown;
  // what is left is counted as dropped), flushes, closes.
  void Close(int drain_timeout_ms = 5000);

  // Encodes `msg` into the next free slot and hands it to the writer. False (counted) if the ring is
  // full or the message does not fit a slot.
  template <typename M>
  bool Push(const char* channel, const M& msg, std::int64_t utime) noexcept {
    Slot* s = Claim();
    if (!s) return false;
    const int n = msg.getEncodedSize();
    if (n <= 0 || static_cast<std::size_t>(n) > slot_bytes_ || msg.encode(s->data, 0, n) != n) {
      dropped_full_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    s->len = n;
    s->utime = utime;
    std::strncpy(s->channel, channel, sizeof(s->channel) - 1);
    s->channel[sizeof(s->channel) - 1] = '\0';
    Publish();
    return true;
  }

  LogWriterStats stats() const noexcept;
  bool is_open() const noexcept { return fd_ >= 0; }

 private:
  struct Slot {
    char channel[32] = {};
    std::int64_t utime = 0;
    std::int32_t len = 0;
    std::uint8_t* data = nullptr;
  };
  Slot* Claim() noexcept;
  void Publish() noexcept;
  void Loop();
  // Writes one whole event or nothing (see the policy above). True if written.
  bool WriteEvent(const Slot& s) noexcept;

  std::size_t n_slots_, slot_bytes_;
  std::vector<Slot> slots_;
  std::unique_ptr<std::uint8_t[]> storage_;
  alignas(64) std::atomic<std::uint64_t> head_{0};  // producer
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // writer
  std::atomic<std::uint64_t> written_{0}, dropped_full_{0}, dropped_write_{0}, errors_{0}, cut_back_{0};
  std::atomic<bool> stop_{false}, stopped_{false};
  std::atomic<std::int64_t> drain_deadline_ns_{0};
  int fd_ = -1;
  std::uint64_t good_bytes_ = 0;  // end of the last whole event in the file
  std::int64_t eventnum_ = 0;
  std::thread thread_;
};

}  // namespace svoc::app
