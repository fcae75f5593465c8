// LogWriter (svoc-rt --log): a full disk and a slow disk lose log events, never block the producer,
// and every lost event is counted: written + dropped == pushed, always.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include <lcm/eventlog.h>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>

#include "app/log_writer.hpp"

namespace svoc::test {
namespace {

std::size_t BatchBytes() {
  const svoc_lcm::telemetry_batch_t b{};
  return static_cast<std::size_t>(b.getEncodedSize()) + 64;
}

TEST(LogWriter, EveryEventReachesAHealthyFileInOrder) {
  const std::string path = "/tmp/svoc_logwriter_ok_" + std::to_string(getpid()) + ".lcm";
  app::LogWriter w(64, BatchBytes());
  std::string err;
  ASSERT_TRUE(w.Open(path, &err)) << err;
  svoc_lcm::status_t st{};
  int pushed = 0;
  for (int i = 0; i < 1000; ++i) {
    st.seq = i;
    while (!w.Push("SVOC_STATUS_RT", st, i)) std::this_thread::yield();  // a healthy disk keeps up
    ++pushed;
  }
  w.Close();
  const app::LogWriterStats s = w.stats();
  EXPECT_EQ(s.written, 1000u);
  EXPECT_EQ(s.errors, 0u);
  EXPECT_EQ(s.dropped_write, 0u);
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  ASSERT_NE(log, nullptr);
  std::int64_t expect = 0;
  while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
    svoc_lcm::status_t r{};
    ASSERT_GE(r.decode(e->data, 0, e->datalen), 0);
    EXPECT_EQ(r.seq, expect);
    EXPECT_EQ(e->timestamp, expect);
    ++expect;
    lcm_eventlog_free_event(e);
  }
  lcm_eventlog_destroy(log);
  EXPECT_EQ(expect, 1000);
  std::filesystem::remove(path);
}

TEST(LogWriter, AFullDiskLosesEveryEventCountedAndNeverBlocks) {
  // /dev/full: every write(2) fails with ENOSPC, like a full file system.
  app::LogWriter w(64, BatchBytes());
  std::string err;
  ASSERT_TRUE(w.Open("/dev/full", &err)) << err;
  auto batch = std::make_unique<svoc_lcm::telemetry_batch_t>();
  batch->count = 20;
  std::uint64_t pushed = 0, refused = 0;
  for (int i = 0; i < 2000; ++i) {
    if (w.Push("SVOC_TELEM_FULL", *batch, i)) ++pushed;
    else ++refused;
    if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  w.Close();
  const app::LogWriterStats s = w.stats();
  EXPECT_EQ(s.written, 0u);
  EXPECT_EQ(s.dropped_write, pushed);  // every event handed to the writer failed and was counted
  EXPECT_EQ(s.dropped_full, refused);
  EXPECT_EQ(s.dropped(), 2000u);
  EXPECT_GE(s.errors, pushed);
}

TEST(LogWriter, ASlowDiskFillsTheRingAndTheExcessIsDroppedAndCounted) {
  // A FIFO read at ~200 kB/s stands for a disk much slower than full-rate telemetry (~15 MB/s).
  const std::string fifo = "/tmp/svoc_logwriter_fifo_" + std::to_string(getpid());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> read_bytes{0};
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    char buf[4096];
    while (fd >= 0) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) break;
      read_bytes += static_cast<std::uint64_t>(n);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // 4 KiB / 20 ms
    }
    if (fd >= 0) ::close(fd);
    (void)stop;
  });
  app::LogWriter w(32, BatchBytes());
  std::string err;
  ASSERT_TRUE(w.Open(fifo, &err)) << err;
  auto batch = std::make_unique<svoc_lcm::telemetry_batch_t>();
  batch->count = 20;
  std::uint64_t pushed = 0, refused = 0;
  for (int i = 0; i < 500; ++i) {  // 0.5 s of full-rate telemetry, 1 batch per ms
    if (w.Push("SVOC_TELEM_FULL", *batch, i)) ++pushed;
    else ++refused;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  w.Close(200);  // a stuck disk cannot hang the shutdown: what is left is counted
  reader.join();
  const app::LogWriterStats s = w.stats();
  EXPECT_GT(refused, 0u) << "the ring must have filled";
  EXPECT_EQ(s.dropped_full, refused);
  EXPECT_EQ(s.written + s.dropped_write, pushed);
  EXPECT_EQ(s.written + s.dropped(), 500u);
  EXPECT_GT(s.written, 0u);
  std::filesystem::remove(fifo);
}

}  // namespace
}  // namespace svoc::test
