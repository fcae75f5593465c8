// The programs that write results (svoc-sim, svoc-log-report) and read the parameter table and the
// scenarios (also svoc-rt, svoc-plant, svoc-board-emu), run as processes: a full or read-only disk,
// an interrupted run, a reused folder, hostile scenario names and paths, a plant sample time other
// than the controller's, setpoints over the rating, a torn LCM log. Each case is a way a careless or
// hostile user got a wrong, mixed or half-written result (or a crash) before; now: the exit code
// says what happened (0 ok, 1 could not complete, 2 bad input, 128 + signal interrupted), the
// message names the file and the reason, and results are written whole or not at all.
// The disks are tmpfs in this test's private mount namespace (tests/support/private_disks.hpp).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include <svoc_lcm/telemetry_batch_t.hpp>

#include "rt_app/app/lcm_log_format.hpp"
#include "rt_app/output/output_set.hpp"
#include "tests/support/hil_test_util.hpp"
#include "tests/support/private_disks.hpp"

namespace svoc::test {
namespace {

namespace fs = std::filesystem;
[[maybe_unused]] const ::testing::Environment* const kDisks =
    ::testing::AddGlobalTestEnvironment(new PrivateDisksEnvironment(256 * 1024));

const std::string kRoot = SVOC_SOURCE_DIR;
const std::string kConfig = kRoot + "/config/svoc.toml";

struct Result {
  int rc = -1;
  std::string out;
};

Result RunTool(std::vector<std::string> argv, const std::string& tmp) {
  const std::string log = tmp + "/run.log";
  const Child c = Spawn(argv, log);
  Result r;
  r.rc = Wait(c);
  r.out = Slurp(log);
  return r;
}

// A 0.2 s scenario (4000 samples: a 1 MB timeseries.csv, more than the small disk holds).
std::string Scenario(const std::string& name, const std::string& extra = "") {
  return "name = \"" + name + "\"\nduration_s = 0.2\n[initial]\np_total_w = 300.0\n" + extra +
         "[[window]]\nname = \"w\"\nt0_s = 0.1\nt1_s = 0.2\n";
}

std::string Write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::vector<std::string> Names(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

// "file:line:" of the first line of `path` that starts with `prefix`.
std::string LineOf(const std::string& path, const std::string& prefix) {
  std::ifstream f(path);
  std::string line;
  for (int n = 1; std::getline(f, line); ++n)
    if (line.rfind(prefix, 0) == 0) return path + ":" + std::to_string(n) + ":";
  ADD_FAILURE() << prefix << " not in " << path;
  return "?";
}

class ResultIntegrity : public ::testing::Test {
 protected:
  void SetUp() override {
    ClearDisk(Disks().small);
    tmp_ = TmpDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(tmp_); }
  Result Sim(std::vector<std::string> args) {
    args.insert(args.begin(), {SVOC_SIM_BIN, "-c", kConfig, "--solver", "exact"});
    return RunTool(args, tmp_);
  }
  const std::string& small() const { return Disks().small; }
  std::string tmp_;
};

// ---- full disk (svoc-sim, svoc-log-report) ----

TEST_F(ResultIntegrity, SvocSimOnAFullDiskExitsOneNamingTheFileAndKeepsThePreviousCompleteSet) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string dir = small() + "/run";
  ASSERT_EQ(Sim({"-s", sc, "-o", dir, "--no-timeseries", "-q"}).rc, 0);  // a previous, complete set
  const std::string before = Slurp(dir + "/metrics.json");
  ASSERT_NE(before.find("\"ok\": true"), std::string::npos);
  const Result r = Sim({"-s", sc, "-o", dir});  // the 1 MB time series does not fit
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find(dir + "/timeseries.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::strerror(ENOSPC)), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("total:"), std::string::npos) << "printed success: " << r.out;
  EXPECT_EQ(Names(dir), std::vector<std::string>{"metrics.json"}) << "a half-written file was left";
  EXPECT_EQ(Slurp(dir + "/metrics.json"), before);
}

TEST_F(ResultIntegrity, SvocSimWhoseMetricsDoNotFitExitsOneAndLeavesNoEmptyMetrics) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string dir = small() + "/run";
  fs::create_directories(dir);
  {  // fill the disk up to ~200 bytes
    std::ofstream fill(small() + "/filler");
    const std::string block(4096, 'f');
    while (fill.write(block.data(), block.size())) fill.flush();
  }
  const Result r = Sim({"-s", sc, "-o", dir, "--no-timeseries"});
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find(dir + "/metrics.json"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::strerror(ENOSPC)), std::string::npos) << r.out;
  EXPECT_TRUE(Names(dir).empty()) << "left: " << Names(dir).size() << " files";
}

// A synthetic full-rate log: `samples` telemetry samples in batches of 20, seq 0.., t = k * 50 us.
void WriteTelemetryLog(const std::string& path, int samples, std::vector<std::uint64_t>* event_offsets = nullptr) {
  std::ofstream f(path, std::ios::binary);
  auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
  const std::string ch = "SVOC_TELEM_FULL";
  std::vector<std::uint8_t> buf;
  for (int k = 0, ev = 0; k < samples; ++ev) {
    b->count = 20;
    for (int i = 0; i < 20; ++i, ++k) {
      b->samples[i] = svoc_lcm::telemetry_t{};
      b->samples[i].seq = k;
      b->samples[i].t_s = k * 50e-6;
      b->samples[i].freq_hz = 50.0;
      for (int x = 0; x < 3; ++x) b->samples[i].v_pcc_v[x] = 70.0 * std::cos(2 * M_PI * 50 * k * 50e-6 - x * 2.0944);
    }
    const int n = b->getEncodedSize();
    buf.assign(static_cast<std::size_t>(n), 0);
    b->encode(buf.data(), 0, n);
    std::uint8_t h[app::kLcmLogHeaderBytes];
    app::EncodeEventHeader(h, ev, ev * 1000, static_cast<std::int32_t>(ch.size()), n);
    if (event_offsets) event_offsets->push_back(static_cast<std::uint64_t>(f.tellp()));
    f.write(reinterpret_cast<const char*>(h), sizeof h);
    f.write(ch.data(), static_cast<std::streamsize>(ch.size()));
    f.write(reinterpret_cast<const char*>(buf.data()), n);
  }
}

TEST_F(ResultIntegrity, SvocLogReportOnAFullDiskExitsOneNamingTheFileAndLeavesNoHalfResult) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string log = tmp_ + "/rt.lcmlog";
  WriteTelemetryLog(log, 4000);
  const std::string dir = small() + "/hil";
  const Result r = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", log, "-s", sc, "-o", dir}, tmp_);
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find(dir + "/timeseries.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::strerror(ENOSPC)), std::string::npos) << r.out;
  EXPECT_TRUE(Names(dir).empty());
  // The same log on a disk with room: the whole set, exit 0.
  const std::string ok_dir = tmp_ + "/hil";
  const Result ok = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", log, "-s", sc, "-o", ok_dir}, tmp_);
  EXPECT_EQ(ok.rc, 0) << ok.out;
  EXPECT_EQ(Names(ok_dir), (std::vector<std::string>{"metrics.json", "timeseries.csv"}));
}

// ---- a torn LCM log ----

TEST_F(ResultIntegrity, SvocLogReportCheckOnlyReportsATornOrTruncatedLogAndExitsNonZero) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string log = tmp_ + "/rt.lcmlog";
  std::vector<std::uint64_t> off;
  WriteTelemetryLog(log, 4000, &off);  // 200 events
  const Result whole = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", log, "-s", sc, "--check-only"}, tmp_);
  EXPECT_EQ(whole.rc, 0) << whole.out;
  EXPECT_NE(whole.out.find("4000 samples (seq 0..3999), 0 lost"), std::string::npos) << whole.out;
  // What a short write after ENOSPC left (before the writer cut it back): event 100 torn in the
  // middle, then the disk freed up and events 101.. were written whole.
  std::string bytes = Slurp(log);
  const std::uint64_t torn = off[100] + (off[101] - off[100]) / 2;
  const std::string damaged = bytes.substr(0, torn) + bytes.substr(off[101]);
  Write(tmp_ + "/torn.lcmlog", damaged);
  const Result t = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", tmp_ + "/torn.lcmlog", "-s", sc, "--check-only"}, tmp_);
  EXPECT_EQ(t.rc, 1) << t.out;
  EXPECT_NE(t.out.find("199 whole events, " + std::to_string(torn - off[100]) + " unreadable bytes"), std::string::npos)
      << t.out;
  EXPECT_NE(t.out.find("20 lost"), std::string::npos) << t.out;  // the torn event's 20 samples
  // A log that ends inside an event (the writer was killed mid-write).
  Write(tmp_ + "/cut.lcmlog", bytes.substr(0, off[199] + 100));
  const Result c = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", tmp_ + "/cut.lcmlog", "-s", sc, "--check-only"}, tmp_);
  EXPECT_EQ(c.rc, 1) << c.out;
  EXPECT_NE(c.out.find("199 whole events, 0 unreadable bytes, 100 bytes of a truncated last event"), std::string::npos)
      << c.out;
}

TEST_F(ResultIntegrity, SvocRtLogOnAFullDiskHoldsOnlyWholeEventsAndCheckOnlyReportsTheLoss) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string log = small() + "/rt.lcmlog";  // 4000 samples = 200 batches of ~11 kB: 23 fit
  const Result rt = RunTool({SVOC_RT_BIN, "-c", kConfig, "--frontend", "loopback", "--ops-url", "memq://", "--no-mlock",
                             "-q", "-s", sc, "--log", log}, tmp_);
  EXPECT_EQ(rt.rc, 0) << rt.out;  // the run itself is untouched
  EXPECT_NE(rt.out.find("WARNING: the log lost"), std::string::npos) << rt.out;
  const Result c = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", log, "-s", sc, "--check-only"}, tmp_);
  EXPECT_EQ(c.rc, 1) << c.out;
  EXPECT_NE(c.out.find(" 0 unreadable bytes, 0 bytes of a truncated last event"), std::string::npos) << c.out;
  EXPECT_TRUE(std::regex_search(c.out, std::regex("status in the log counts [1-9][0-9]* log events lost"))) << c.out;
}

// ---- interrupted runs, reused folders ----

void InterruptedRunIsMarked(ResultIntegrity* t, int sig, int expect_rc, const char* name, const std::string& tmp) {
  // 60 s of ARKODE: several seconds of run; the signal comes once rows are being written.
  const std::string sc = Write(tmp + "/long.toml", "name = \"long\"\nduration_s = 60.0\n[initial]\np_total_w = 300.0\n");
  const std::string dir = tmp + "/run";
  fs::create_directories(dir);
  Write(dir + "/metrics.json", "{\"scenario\": \"another run\"}");
  const Child c = Spawn({SVOC_SIM_BIN, "-c", kConfig, "-s", sc, "-o", dir, "--decimate", "10"}, tmp + "/run.log");
  bool rows = false;
  for (int i = 0; i < 600 && !rows; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.path().filename().string().find("timeseries.csv") != std::string::npos && fs::file_size(e.path()) > 100000) rows = true;
  }
  ASSERT_TRUE(rows) << Slurp(tmp + "/run.log");
  kill(c.pid, sig);
  const int rc = Wait(c);
  const std::string out = Slurp(tmp + "/run.log");
  EXPECT_EQ(rc, expect_rc) << out;
  EXPECT_NE(out.find(std::string("interrupted by ") + name), std::string::npos) << out;
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"metrics.json", "timeseries.csv"}));
  const std::string m = Slurp(dir + "/metrics.json");
  EXPECT_NE(m.find(std::string("\"interrupted\": \"") + name + "\""), std::string::npos) << m;
  EXPECT_NE(m.find("\"ok\": false"), std::string::npos) << m;
  EXPECT_EQ(m.find("another run"), std::string::npos) << "the old metrics.json of another run is still there";
  // Whole rows only: every line has the header's 30 fields and ends in a newline.
  const std::string csv = Slurp(dir + "/timeseries.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.back(), '\n');
  std::istringstream lines(csv);
  std::string line;
  std::size_t n = 0;
  while (std::getline(lines, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 29) << "line " << n << ": " << line;
    ++n;
  }
  EXPECT_GT(n, 1u);
  EXPECT_LT(n, 120000u);  // stopped early (60 s at --decimate 10 would be 120 001 lines)
  (void)t;
}

TEST_F(ResultIntegrity, AnInterruptedSvocSimRunIsWrittenWholeMarkedInterruptedAndExits130OnSigint) {
  InterruptedRunIsMarked(this, SIGINT, 130, "SIGINT", tmp_);
}

TEST_F(ResultIntegrity, AnInterruptedSvocSimRunIsWrittenWholeMarkedInterruptedAndExits143OnSigterm) {
  InterruptedRunIsMarked(this, SIGTERM, 143, "SIGTERM", tmp_);
}

TEST_F(ResultIntegrity, AReusedOutputFolderHoldsOnlyTheNewRunsFilesAndKeepsForeignOnes) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string dir = tmp_ + "/run";
  ASSERT_EQ(Sim({"-s", sc, "-o", dir, "-q"}).rc, 0);
  Write(dir + "/notes.txt", "operator's notes");
  ASSERT_EQ(Sim({"-s", sc, "-o", dir, "-q", "--no-timeseries"}).rc, 0);
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"metrics.json", "notes.txt"}))
      << "the previous run's timeseries.csv was kept next to the new metrics.json";
}

TEST_F(ResultIntegrity, ASvocSimRunKilledBySigkillLeavesNoStagingFolderOnceTheNextRunStarts) {
  const std::string sc = Write(tmp_ + "/long.toml", "name = \"long\"\nduration_s = 60.0\n[initial]\np_total_w = 300.0\n");
  const std::string dir = tmp_ + "/run";
  const Child c = Spawn({SVOC_SIM_BIN, "-c", kConfig, "-s", sc, "-o", dir, "--decimate", "10"}, tmp_ + "/killed.log");
  auto staging = [&] {
    std::vector<std::string> v;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().filename().string().starts_with(".staging-")) v.push_back(e.path().string());
    return v;
  };
  for (int i = 0; i < 600 && staging().empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // running, its outputs half written
  kill(c.pid, SIGKILL);
  ASSERT_EQ(Wait(c), 128 + SIGKILL);
  const std::vector<std::string> debris = staging();
  ASSERT_EQ(debris.size(), 1u) << "the killed run left no staging folder to clean: " << Slurp(tmp_ + "/killed.log");
  {
    const out::OutputSet next(dir, {"metrics.json"}, "metrics.json");  // the next set made there removes it
    EXPECT_EQ(next.removed_stale(), debris);
  }
  ASSERT_TRUE(staging().empty());
  // Again, beside a live run's staging folder (this test's set holds its lock): that one is never taken.
  const out::OutputSet live(dir, {"metrics.json"}, "metrics.json");
  const Child again = Spawn({SVOC_SIM_BIN, "-c", kConfig, "-s", sc, "-o", dir, "--decimate", "10"}, tmp_ + "/killed.log");
  for (int i = 0; i < 600 && staging().size() < 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(again.pid, SIGKILL);
  ASSERT_EQ(Wait(again), 128 + SIGKILL);
  std::vector<std::string> dead = staging();
  dead.erase(std::remove(dead.begin(), dead.end(), live.staging()), dead.end());
  ASSERT_EQ(dead.size(), 1u);
  const std::string short_sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const Result r = Sim({"-s", short_sc, "-o", dir, "-q"});
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("removed " + dead[0] + ": the staging folder of a run that was killed"), std::string::npos) << r.out;
  EXPECT_EQ(staging(), std::vector<std::string>{live.staging()}) << "a live run's staging folder was removed";
  EXPECT_TRUE(fs::exists(dir + "/metrics.json"));
}

// ---- other outputs: svoc-rt --histogram, svoc-board-emu --record ----

// Fills the small disk to its last bytes.
void FillDisk(const std::string& disk) {
  std::ofstream fill(disk + "/filler");
  const std::string block(512, 'f');
  while (fill.write(block.data(), block.size())) fill.flush();
}

TEST_F(ResultIntegrity, SvocRtHistogramOnAFullDiskIsExitOneAndLeavesNoEmptyFile) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  FillDisk(small());
  const std::string h = small() + "/h.txt";
  const Result r = RunTool({SVOC_RT_BIN, "-c", kConfig, "--frontend", "loopback", "--no-mlock", "-s", sc, "--steps", "200",
                            "--histogram", h}, tmp_);
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("--histogram " + h + ": write failed: " + std::strerror(ENOSPC)), std::string::npos) << r.out;
  EXPECT_EQ(Names(small()), std::vector<std::string>{"filler"}) << "a half-written histogram or its temporary was left";
  // Written whole where it fits.
  const Result ok = RunTool({SVOC_RT_BIN, "-c", kConfig, "--frontend", "loopback", "--no-mlock", "-s", sc, "--steps", "200",
                             "--histogram", tmp_ + "/h.txt"}, tmp_);
  EXPECT_EQ(ok.rc, 0) << ok.out;
  EXPECT_NE(Slurp(tmp_ + "/h.txt").find("# Total: 000000200\n# Min Latencies"), std::string::npos) << Slurp(tmp_ + "/h.txt");
}

// The board emulator on a pty nobody answers (no controller: every exchange misses after --wait-ms).
struct SilentPty {
  int master = -1;
  std::thread drain;
  std::atomic<bool> stop{false};
  SilentPty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    grantpt(master);
    unlockpt(master);
    const int slave = ::open(ptsname(master), O_RDWR | O_NOCTTY);
    termios t{};
    tcgetattr(slave, &t);
    cfmakeraw(&t);
    tcsetattr(slave, TCSANOW, &t);
    drain = std::thread([this, slave] {  // reads what the board sends, so its writes never block
      char buf[4096];
      while (!stop) {
        pollfd p{slave, POLLIN, 0};
        if (::poll(&p, 1, 20) > 0 && ::read(slave, buf, sizeof buf) <= 0) break;
      }
      ::close(slave);
    });
  }
  ~SilentPty() {
    stop = true;
    drain.join();
    ::close(master);
  }
};

TEST_F(ResultIntegrity, SvocBoardEmuRecordOnAFullDiskIsExitOneAndLeavesNoHalfRecord) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string rec = small() + "/board.csv";
  SilentPty pty;  // 2000 rows of ~400 bytes: 0.8 MB into 256 KiB
  const Result r = RunTool({SVOC_BOARD_EMU_BIN, "--config", kConfig, "--serial-fd", std::to_string(pty.master), "-s", sc,
                            "--samples", "2000", "--wait-ms", "1", "--record", rec}, tmp_);
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("--record " + rec + ": write failed: " + std::strerror(ENOSPC)), std::string::npos) << r.out;
  EXPECT_TRUE(Names(small()).empty()) << "a half-written record was left";
  // An interrupted run keeps the record of the samples it ran, whole rows, under its name.
  const std::string rec2 = tmp_ + "/board.csv";
  const Child c = Spawn({SVOC_BOARD_EMU_BIN, "--config", kConfig, "--serial-fd", std::to_string(pty.master), "-s", sc,
                         "--samples", "0", "--wait-ms", "1", "--record", rec2}, tmp_ + "/emu.log");
  for (int i = 0; i < 500 && !(fs::exists(rec2 + ".partial") && fs::file_size(rec2 + ".partial") > 20000); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(c.pid, SIGTERM);
  EXPECT_EQ(Wait(c), 143) << Slurp(tmp_ + "/emu.log");
  EXPECT_FALSE(fs::exists(rec2 + ".partial"));
  const std::string csv = Slurp(rec2);
  ASSERT_FALSE(csv.empty()) << Slurp(tmp_ + "/emu.log");
  EXPECT_EQ(csv.back(), '\n');
  std::istringstream lines(csv);
  std::size_t n = 0;
  for (std::string line; std::getline(lines, line); ++n) EXPECT_EQ(std::count(line.begin(), line.end(), ','), 21) << line;
  EXPECT_GT(n, 20u);
  EXPECT_NE(Slurp(tmp_ + "/emu.log").find("interrupted by SIGTERM after " + std::to_string(n - 1) + " samples"),
            std::string::npos) << Slurp(tmp_ + "/emu.log");
}

// ---- scenario names and paths ----

TEST_F(ResultIntegrity, UnsafeOrDuplicateScenarioNamesAreRefusedWithExit2AndNothingIsWritten) {
  const std::string good = Write(tmp_ + "/good.toml", Scenario("good"));
  const std::string dir = tmp_ + "/a/b/out";
  for (const std::string& name : std::vector<std::string>{"../../escaped", "", ".", "..", "sub/dir", "-rf", ".hidden", "tab\\there",
                                 "bell\\u0007", std::string(65, 'n')}) {
    const std::string bad = Write(tmp_ + "/bad.toml", Scenario(name));
    const Result r = Sim({"-s", bad, good, "-o", dir});
    EXPECT_EQ(r.rc, 2) << name << ": " << r.out;
    EXPECT_NE(r.out.find("bad.toml:1:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("name: "), std::string::npos) << r.out;
    EXPECT_EQ(Sim({"-s", bad, "--check"}).rc, 2) << name;
  }
  EXPECT_FALSE(fs::exists(tmp_ + "/a")) << "something was written";
  EXPECT_FALSE(fs::exists(tmp_ + "/escaped"));
  const std::string twin = Write(tmp_ + "/twin.toml", Scenario("good"));
  const Result d = Sim({"-s", good, twin, "-o", dir});
  EXPECT_EQ(d.rc, 2) << d.out;
  EXPECT_NE(d.out.find("twin.toml: name: \"good\" is also the name of " + good), std::string::npos) << d.out;
  EXPECT_FALSE(fs::exists(tmp_ + "/a"));
}

TEST_F(ResultIntegrity, AnUncreatableOrReadOnlyOutputFolderIsExit2WithTheReasonNotACrash) {
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  Write(tmp_ + "/afile", "x");
  const Result f = Sim({"-s", sc, "-o", tmp_ + "/afile/sub"});
  EXPECT_EQ(f.rc, 2) << f.out;
  EXPECT_NE(f.out.find("afile/sub: cannot create the output folder: Not a directory"), std::string::npos) << f.out;
  const Result ro = Sim({"-s", sc, "-o", Disks().readonly + "/out"});
  EXPECT_EQ(ro.rc, 2) << ro.out;
  EXPECT_NE(ro.out.find(std::strerror(EROFS)), std::string::npos) << ro.out;
  const std::string log = tmp_ + "/rt.lcmlog";
  WriteTelemetryLog(log, 4000);
  const Result lr = RunTool({SVOC_LOG_REPORT_BIN, "-c", kConfig, "--log", log, "-s", sc, "-o", Disks().readonly}, tmp_);
  EXPECT_EQ(lr.rc, 2) << lr.out;
  EXPECT_NE(lr.out.find(std::strerror(EROFS)), std::string::npos) << lr.out;
}

TEST_F(ResultIntegrity, ANonUtf8ScenarioPathIsEscapedInTheResultsNotACrash) {
  const std::string odd = tmp_ + "/bad\xff\x01name";
  fs::create_directories(odd);
  const std::string sc = Write(odd + "/short.toml", Scenario("short"));
  const Result r = Sim({"-s", sc, "-o", tmp_ + "/out", "--no-timeseries"});
  EXPECT_EQ(r.rc, 0) << r.out;
  const std::string m = Slurp(tmp_ + "/out/metrics.json");
  EXPECT_NE(m.find("\"file\": \"" + tmp_ + "/bad\\\\xff\\\\x01name/short.toml\""), std::string::npos) << m;
  EXPECT_NE(m.find("\"windows\""), std::string::npos) << "metrics are empty: " << m;
}

// ---- the parameter table and the scenario: what the run refuses, every tool refuses at load ----

TEST_F(ResultIntegrity, APlantSampleTimeOtherThanTheControllersIsRefusedByEveryToolWithBothPlaces) {
  std::string text = Slurp(kConfig);
  const std::regex plant_ts("\\nts_s = 50e-6( +# \\[s\\] macro step)");  // [plant] ts_s
  ASSERT_TRUE(std::regex_search(text, plant_ts));
  const std::string cfg = Write(tmp_ + "/ts.toml", std::regex_replace(text, plant_ts, "\nts_s = 100e-6$1"));
  const std::string sc = Write(tmp_ + "/short.toml", Scenario("short"));
  const std::string log = tmp_ + "/rt.lcmlog";
  WriteTelemetryLog(log, 20);
  // [plant] ts_s is the second ts_s line of the file, [controller] ts_s the first.
  const std::string controller_at = LineOf(cfg, "ts_s = 50e-6");
  std::ifstream f(cfg);
  std::string line, plant_at;
  for (int n = 1; std::getline(f, line); ++n)
    if (line.rfind("ts_s = 100e-6", 0) == 0) plant_at = cfg + ":" + std::to_string(n) + ":";
  const std::vector<std::vector<std::string>> tools{
      {SVOC_SIM_BIN, "-c", cfg, "-s", sc, "--check"},
      {SVOC_SIM_BIN, "-c", cfg, "-s", sc},
      {SVOC_RT_BIN, "-c", cfg, "--frontend", "loopback", "--no-mlock", "-s", sc},
      {SVOC_PLANT_BIN, "-c", cfg, "-s", sc},
      {SVOC_BOARD_EMU_BIN, "--config", cfg, "--can", "vcan0", "-s", sc},
      {SVOC_LOG_REPORT_BIN, "-c", cfg, "--log", log, "-s", sc, "--check-only"},
      {SVOC_FAULT_BIN, "--config", cfg, "--dry-run", "sag", "a", "0.1pu", "--for", "100ms"},
  };
  for (const auto& argv : tools) {
    const Result r = RunTool(argv, tmp_);
    EXPECT_EQ(r.rc, 2) << argv[0] << ": " << r.out;
    EXPECT_NE(r.out.find(plant_at), std::string::npos) << argv[0] << ": " << r.out;
    EXPECT_NE(r.out.find(controller_at), std::string::npos) << argv[0] << ": " << r.out;
    EXPECT_NE(r.out.find("plant.ts_s"), std::string::npos) << r.out;
  }
}

TEST_F(ResultIntegrity, EverySetpointTheRunWouldRefuseIsRefusedByCheckAndBeforeEveryRunWithExit2) {
  // 5000 W total = 1667 VA per phase > S_rated / 3 = 333 VA.
  const std::string over_initial = Write(tmp_ + "/over_initial.toml",
                                         "name = \"oi\"\nduration_s = 0.2\n[initial]\np_total_w = 5000.0\n");
  const std::string over_setpoint =
      Write(tmp_ + "/over_setpoint.toml", Scenario("os", "[[setpoint]]\nt_s = 0.1\np_w = [100.0, 900.0, 100.0]\n"));
  const std::string initial_at = over_initial + ":3:", setpoint_at = over_setpoint + ":5:";
  for (const auto& [file, at] : {std::pair{over_initial, initial_at}, std::pair{over_setpoint, setpoint_at}}) {
    for (const auto& argv : std::vector<std::vector<std::string>>{
             {SVOC_SIM_BIN, "-c", kConfig, "-s", file, "--check"},
             {SVOC_SIM_BIN, "-c", kConfig, "-s", file, "-o", tmp_ + "/never"},
             {SVOC_RT_BIN, "-c", kConfig, "--frontend", "loopback", "--no-mlock", "-s", file},
             {SVOC_PLANT_BIN, "-c", kConfig, "-s", file}}) {
      const Result r = RunTool(argv, tmp_);
      EXPECT_EQ(r.rc, 2) << argv[0] << " " << file << ": " << r.out;
      EXPECT_NE(r.out.find(at), std::string::npos) << argv[0] << ": " << r.out;
      EXPECT_NE(r.out.find("exceeds the per-phase rating"), std::string::npos) << r.out;
    }
  }
  EXPECT_FALSE(fs::exists(tmp_ + "/never"));
}

TEST_F(ResultIntegrity, AScenarioOverTheDocumentedLimitsIsRefusedWithExit2) {
  std::string many;
  for (int i = 0; i < 1001; ++i) many += "[[setpoint]]\nt_s = 0.1\np_total_w = 300.0\n";
  const std::string events = Write(tmp_ + "/events.toml", Scenario("events", many));
  const Result e = Sim({"-s", events, "--check"});
  EXPECT_EQ(e.rc, 2) << e.out;
  EXPECT_NE(e.out.find("over the limit of 1000 events"), std::string::npos) << e.out;
  const std::string big = Write(tmp_ + "/big.toml", Scenario("big", "# " + std::string(1 << 20, 'x') + "\n"));
  const Result b = Sim({"-s", big, "--check"});
  EXPECT_EQ(b.rc, 2) << b.out;
  EXPECT_NE(b.out.find("over the limit of 1048576 bytes"), std::string::npos) << b.out;
  const Result rt = RunTool({SVOC_RT_BIN, "-c", kConfig, "--frontend", "loopback", "--no-mlock", "-s", events}, tmp_);
  EXPECT_EQ(rt.rc, 2) << rt.out;
}

TEST_F(ResultIntegrity, ALogRingThatCannotFitIsRefusedAtStartWithExit2) {
  std::string text = Slurp(kConfig);
  const std::regex key("\\nlog_queue_batches = 4096");
  ASSERT_TRUE(std::regex_search(text, key));
  const std::string cfg = Write(tmp_ + "/lq.toml", std::regex_replace(text, key, "\nlog_queue_batches = 1000000"));
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = RunTool({SVOC_RT_BIN, "-c", cfg, "--frontend", "loopback", "--no-mlock", "--steps", "10", "--log",
                        tmp_ + "/x.lcm"}, tmp_);
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("rt.log_queue_batches: 1000000 is out of range"), std::string::npos) << r.out;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10)) << "tried to allocate the ring";
}

}  // namespace
}  // namespace svoc::test
