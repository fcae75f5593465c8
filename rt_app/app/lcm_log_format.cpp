#include "rt_app/app/lcm_log_format.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace svoc::app {
namespace {

void Put(std::uint8_t* p, std::uint64_t v, int bytes) noexcept {
  for (int i = bytes - 1; i >= 0; --i, v >>= 8) p[i] = static_cast<std::uint8_t>(v & 0xff);
}

std::uint64_t Get(const std::uint8_t* p, int bytes) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

bool MagicAt(const std::uint8_t* b, std::uint64_t size, std::uint64_t off) {
  return off + 4 <= size && Get(b + off, 4) == kLcmLogMagic;
}

// The length of a whole event at `off`, 0 if there is none (see ScanLcmLog). `*past_end`: the
// header is sane but the file ends inside the event.
std::uint64_t WholeEventAt(const std::uint8_t* b, std::uint64_t size, std::uint64_t off, bool* past_end) {
  *past_end = false;
  if (!MagicAt(b, size, off)) return 0;
  if (off + kLcmLogHeaderBytes > size) {
    *past_end = true;
    return 0;
  }
  const auto ch = static_cast<std::int32_t>(Get(b + off + 20, 4));
  const auto dl = static_cast<std::int32_t>(Get(b + off + 24, 4));
  if (ch <= 0 || ch >= kLcmLogMaxChannel || dl < 0 || dl > kLcmLogMaxData) return 0;
  const std::uint64_t len = kLcmLogHeaderBytes + static_cast<std::uint64_t>(ch) + static_cast<std::uint64_t>(dl);
  if (off + len > size) {
    *past_end = true;
    return 0;
  }
  if (off + len != size && !MagicAt(b, size, off + len)) return 0;
  return len;
}

}  // namespace

void EncodeEventHeader(std::uint8_t* out, std::int64_t eventnum, std::int64_t timestamp_us, std::int32_t channel_len,
                       std::int32_t data_len) noexcept {
  Put(out, kLcmLogMagic, 4);
  Put(out + 4, static_cast<std::uint64_t>(eventnum), 8);
  Put(out + 12, static_cast<std::uint64_t>(timestamp_us), 8);
  Put(out + 20, static_cast<std::uint32_t>(channel_len), 4);
  Put(out + 24, static_cast<std::uint32_t>(data_len), 4);
}

std::string LcmLogScan::Describe() const {
  if (!error.empty()) return error;
  std::string s = std::to_string(events) + " whole events, " + std::to_string(unreadable_bytes) + " unreadable bytes";
  if (damaged_regions) s += " (" + std::to_string(damaged_regions) + " damaged regions)";
  s += ", " + std::to_string(truncated_bytes) + " bytes of a truncated last event";
  if (eventnum_gaps) s += ", " + std::to_string(eventnum_gaps) + " event-number gaps";
  return s;
}

LcmLogScan ScanLcmLog(const std::string& path, const std::function<void(const LcmLogEvent&)>& on_event,
                      const std::function<bool()>& stop) {
  LcmLogScan r;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    r.error = path + ": cannot open: " + std::strerror(errno);
    return r;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    r.error = path + ": not a regular file";
    ::close(fd);
    return r;
  }
  r.file_bytes = static_cast<std::uint64_t>(st.st_size);
  if (r.file_bytes == 0) {
    ::close(fd);
    return r;
  }
  void* map = ::mmap(nullptr, r.file_bytes, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) {
    r.error = path + ": cannot map: " + std::strerror(errno);
    return r;
  }
  ::madvise(map, r.file_bytes, MADV_SEQUENTIAL);
  const auto* b = static_cast<const std::uint8_t*>(map);
  const std::uint64_t size = r.file_bytes;
  std::uint64_t off = 0;
  std::int64_t last_num = -1;
  while (off < size) {
    if (stop && stop()) break;
    bool past_end = false;
    const std::uint64_t len = WholeEventAt(b, size, off, &past_end);
    if (len == 0) {
      // Damaged: skip to the next whole event (or to the end).
      std::uint64_t next = off + 1;
      bool tail = past_end;
      while (next < size) {
        bool pe = false;
        if (MagicAt(b, size, next) && WholeEventAt(b, size, next, &pe) > 0) break;
        ++next;
      }
      if (next >= size && tail) {
        r.truncated_bytes += size - off;
      } else {
        r.unreadable_bytes += next - off;
        ++r.damaged_regions;
      }
      off = next;
      continue;
    }
    LcmLogEvent e;
    e.eventnum = static_cast<std::int64_t>(Get(b + off + 4, 8));
    e.timestamp_us = static_cast<std::int64_t>(Get(b + off + 12, 8));
    const auto ch = static_cast<std::size_t>(Get(b + off + 20, 4));
    e.channel = std::string_view(reinterpret_cast<const char*>(b + off + kLcmLogHeaderBytes), ch);
    e.data = b + off + kLcmLogHeaderBytes + ch;
    e.data_len = static_cast<std::int32_t>(Get(b + off + 24, 4));
    if (last_num >= 0 && e.eventnum != last_num + 1) ++r.eventnum_gaps;
    last_num = e.eventnum;
    ++r.events;
    if (on_event) on_event(e);
    off += len;
  }
  ::munmap(map, size);
  return r;
}

}  // namespace svoc::app
