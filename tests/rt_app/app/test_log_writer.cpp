// LogWriter (svoc-rt --log): a full disk and a slow disk lose log events, never block the producer,
// and every lost event is counted: written + dropped == pushed, always.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include <lcm/eventlog.h>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>

#include "rt_app/app/lcm_log_format.hpp"
#include "rt_app/app/log_writer.hpp"
#include "tests/support/private_disks.hpp"

namespace svoc::test {
namespace {

// A 256 KiB tmpfs that fills after ~16 telemetry batches (tests/support/private_disks.hpp).
[[maybe_unused]] const ::testing::Environment* const kDisks =
    ::testing::AddGlobalTestEnvironment(new PrivateDisksEnvironment(256 * 1024));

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

TEST(LogWriter, AShortWriteOnAFullDiskIsCutBackSoTheLogHoldsOnlyWholeEvents) {
  // A real file system running full: the write that crosses the end is short (part of the event
  // reaches the file, then ENOSPC). LCM's reader would read the rest of the log as that event's data.
  ClearDisk(Disks().small);
  const std::string path = Disks().small + "/rt.lcmlog";
  app::LogWriter w(256, BatchBytes());
  std::string err;
  ASSERT_TRUE(w.Open(path, &err)) << err;
  auto batch = std::make_unique<svoc_lcm::telemetry_batch_t>();
  batch->count = 20;
  for (int i = 0; i < 40; ++i) {  // 40 x 15.6 kB into 256 KiB
    batch->samples[0].seq = i;
    while (!w.Push("SVOC_TELEM_FULL", *batch, i)) std::this_thread::yield();
  }
  w.Close();
  const app::LogWriterStats s = w.stats();
  // tmpfs holds exactly its size in file data: as many whole events as fit, no more.
  const std::size_t event_bytes =
      app::kLcmLogHeaderBytes + std::strlen("SVOC_TELEM_FULL") + static_cast<std::size_t>(batch->getEncodedSize());
  EXPECT_EQ(s.written, 256u * 1024u / event_bytes);
  EXPECT_EQ(s.written + s.dropped_write, 40u);  // every event either whole in the file or counted lost
  EXPECT_GE(s.cut_back, 1u) << "the disk filled in the middle of an event: it must have been cut back";
  EXPECT_FALSE(s.stopped);
  std::vector<std::int64_t> seqs;
  const app::LcmLogScan scan = app::ScanLcmLog(path, [&](const app::LcmLogEvent& e) {
    svoc_lcm::telemetry_batch_t b;
    ASSERT_GE(b.decode(e.data, 0, e.data_len), 0);
    seqs.push_back(b.samples[0].seq);
  });
  EXPECT_TRUE(scan.whole()) << scan.Describe();
  EXPECT_EQ(scan.events, s.written);
  EXPECT_EQ(scan.eventnum_gaps, 0u);
  EXPECT_EQ(scan.file_bytes, s.written * event_bytes);
  for (std::size_t i = 0; i < seqs.size(); ++i) EXPECT_EQ(seqs[i], static_cast<std::int64_t>(i));
}

TEST(LcmLogScan, CountsTheBytesOfATornEventAndOfATruncatedEnd) {
  const std::string path = "/tmp/svoc_logscan_" + std::to_string(getpid()) + ".lcm";
  std::string file;
  std::vector<std::size_t> at;
  for (int i = 0; i < 6; ++i) {
    std::uint8_t h[app::kLcmLogHeaderBytes];
    const std::string data(100 + i, static_cast<char>('a' + i));
    app::EncodeEventHeader(h, i, i, 4, static_cast<std::int32_t>(data.size()));
    at.push_back(file.size());
    file += std::string(reinterpret_cast<const char*>(h), sizeof h) + "CHAN" + data;
  }
  // Event 2 torn after 50 bytes, event 5 cut after 40.
  const std::string damaged = file.substr(0, at[2] + 50) + file.substr(at[3], at[5] + 40 - at[3]);
  std::ofstream(path, std::ios::binary) << damaged;
  std::vector<std::int64_t> nums;
  const app::LcmLogScan s = app::ScanLcmLog(path, [&](const app::LcmLogEvent& e) {
    nums.push_back(e.eventnum);
    EXPECT_EQ(e.channel, "CHAN");
    EXPECT_EQ(e.data_len, 100 + e.eventnum);
    EXPECT_EQ(e.data[0], 'a' + e.eventnum);
  });
  EXPECT_EQ(nums, (std::vector<std::int64_t>{0, 1, 3, 4}));
  EXPECT_EQ(s.unreadable_bytes, 50u);
  EXPECT_EQ(s.damaged_regions, 1u);
  EXPECT_EQ(s.truncated_bytes, 40u);
  EXPECT_EQ(s.eventnum_gaps, 1u);
  EXPECT_FALSE(s.whole());
  std::ofstream(path, std::ios::binary) << file;
  const app::LcmLogScan ok = app::ScanLcmLog(path, nullptr);
  EXPECT_TRUE(ok.whole()) << ok.Describe();
  EXPECT_EQ(ok.events, 6u);
  std::filesystem::remove(path);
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
