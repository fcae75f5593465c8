// The LCM log file format (the one lcm-logger writes and lcm_eventlog reads), in one place for
// svoc-rt's log writer and svoc-log-report's reader. Each event, big-endian:
//   magic 0xEDA1DA01 (4) | eventnum (8) | timestamp us (8) | channel length (4) | data length (4) |
//   channel | data
// LCM's own reader (lcm_eventlog_read_next_event) silently skips to the next magic word and reads a
// torn event's length over the events after it, then reports a clean end of file: a damaged log
// looks whole. ScanLcmLog reads strictly and says how many bytes could not be read and whether the
// file ends inside an event. NOT real-time safe (file I/O, allocates) except EncodeEventHeader.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <string_view>

namespace svoc::app {

inline constexpr std::uint32_t kLcmLogMagic = 0xEDA1DA01u;
inline constexpr std::size_t kLcmLogHeaderBytes = 28;
inline constexpr std::int32_t kLcmLogMaxChannel = 1000;          // lcm_eventlog's own sanity bound
inline constexpr std::int32_t kLcmLogMaxData = 256 * 1024 * 1024;  // LCM's largest message

// Fills the 28-byte header. Real-time safe (no allocation).
void EncodeEventHeader(std::uint8_t* out, std::int64_t eventnum, std::int64_t timestamp_us,
                       std::int32_t channel_len, std::int32_t data_len) noexcept;

struct LcmLogEvent {
  std::int64_t eventnum = 0, timestamp_us = 0;
  std::string_view channel;
  const std::uint8_t* data = nullptr;
  std::int32_t data_len = 0;
};

struct LcmLogScan {
  std::uint64_t events = 0;            // whole events read
  std::uint64_t unreadable_bytes = 0;  // bytes inside the file that are not part of a whole event
  std::uint64_t damaged_regions = 0;   // runs of such bytes (each one a torn or corrupt event)
  std::uint64_t truncated_bytes = 0;   // bytes at the end that start an event the file does not hold whole
  std::uint64_t eventnum_gaps = 0;     // events whose eventnum is not the previous one + 1
  std::uint64_t file_bytes = 0;
  std::string error;                   // the file could not be read at all (open / read error)
  bool whole() const { return error.empty() && unreadable_bytes == 0 && truncated_bytes == 0; }
  std::string Describe() const;        // "12 events; 0 unreadable bytes; ..."
};

// Reads `path` event by event, calling `on_event` for every whole one (the view is valid during the
// call). An event is whole when its header is sane, the file holds all of it, and the next bytes are
// another event's magic or the end of the file; otherwise the bytes up to the next whole event are
// counted unreadable (or truncated, at the end). `stop` (optional) is polled between events.
LcmLogScan ScanLcmLog(const std::string& path, const std::function<void(const LcmLogEvent&)>& on_event,
                      const std::function<bool()>& stop = {});

}  // namespace svoc::app
