// Link faults between svoc-rt and svoc-board-emu, as real processes, through the seeded fault-injecting
// man in the middle of tests/support/faulty_link.hpp:
//
//   svoc-rt --frontend serial --serial-dev LINK <-> pty <-> SerialFaultProxy <-> pty <-> svoc-board-emu --serial-fd
//   svoc-rt --frontend can --can-if vcan0 <-> CanFaultGateway <-> vcan1 <-> svoc-board-emu --can vcan1
//
// Every expectation follows from the configured fractions, seeds and the documented policies
// (docs/BOARD_PROTOCOL.md section 5 and "Link faults"; the controller's protection.hpp):
//  * the proxy's actions are a hash of (seed, direction, kind, index) (Decide()); for measurements
//    index == sample, so the affected measurements are predicted before the run and compared with
//    what the proxy did; the number of affected frames must lie within 4 sigma of fraction x frames;
//  * the board's decoder counters equal what the proxy did in that direction (serial: one single-bit
//    flip = exactly one CRC / COBS rejection and one rolling-counter gap; a duplicate = one "repeated";
//    a frame delayed behind the next one = one "old" (bad_counter));
//  * the board misses exactly the samples whose measurement or command was lost (the lock-step
//    exchange), and trips (gates off, TRIP_CMD_TIMEOUT, BOARD_FAULT code 4) iff N_miss = 3 of them are
//    consecutive;
//  * every command the board applied equals, within the 0.01 V quantisation, what svoc-rt sent for
//    that sample (its --log): a corrupted command is never applied.
// The board's lock-step wait (--wait-ms) is the deadline of one exchange: a lost frame costs that much
// wall time, so the runs are short (2000 samples on the host, 1200 in the VM). It must also exceed any
// stall of svoc-rt on a loaded host (else the board counts a miss the proxy did not cause): 100 ms for
// the fraction cases, 1 s for the burst cases (a stall of ~300 ms was seen on the shared 2-core host).
#include <gtest/gtest.h>
#include <gtest/gtest-spi.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "tests/support/faulty_link.hpp"
#include "tests/support/hil_test_util.hpp"

namespace svoc::test {
namespace {

const std::string kRoot = SVOC_SOURCE_DIR;
const std::string kScenario = kRoot + "/scenarios/hil/fig11_fault_a_0p1_short.toml";
constexpr int kNMiss = 3;          // board: N_miss (BOARD_PROTOCOL.md section 5)
constexpr int kMaxBadSamples = 3;  // controller: [controller.protection] max_bad_samples
constexpr double kQV = 0.01;       // V_REF scaling (V per LSB)

std::string TmpDir(const std::string& name) {
  const std::string d = std::filesystem::temp_directory_path().string() + "/svoc_linkfault_" + name + "_" +
                        std::to_string(getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

struct BoardRow {
  long sample = 0;
  unsigned status = 0;
  int latched = 0, gates = 0, cmd_ok = 0, cmd_gate = 0;
  double cmd[3] = {0, 0, 0};
};

std::vector<BoardRow> ReadBoard(const std::string& path) {
  std::vector<BoardRow> v;
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  while (std::getline(f, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    if (c.size() != 22) continue;
    BoardRow r;
    r.sample = std::stol(c[0]);
    r.status = static_cast<unsigned>(std::stoul(c[11]));
    r.latched = std::stoi(c[12]);
    r.gates = std::stoi(c[16]);
    r.cmd_ok = std::stoi(c[17]);
    for (int k = 0; k < 3; ++k) r.cmd[k] = std::stod(c[18 + static_cast<std::size_t>(k)]);
    r.cmd_gate = std::stoi(c[21]);
    v.push_back(r);
  }
  return v;
}

std::map<std::int64_t, svoc_lcm::telemetry_t> ReadTelemetry(const std::string& log) {
  std::map<std::int64_t, svoc_lcm::telemetry_t> v;
  for (const auto& raw : ReadLog(log, "SVOC_TELEM_FULL")) {
    auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
    if (b->decode(raw.data(), 0, static_cast<int>(raw.size())) < 0) continue;
    for (int i = 0; i < b->count; ++i) v[b->samples[i].sample] = b->samples[i];
  }
  return v;
}

// "key=value" from a summary line that starts with `prefix`.
std::int64_t Field(const std::string& out, const std::string& prefix, const std::string& key) {
  const auto p = out.find(prefix);
  if (p == std::string::npos) return -1;
  const auto e = out.find('\n', p);
  const std::string line = out.substr(p, e - p);
  const auto k = line.find(" " + key + "=");
  if (k == std::string::npos) return -1;
  return std::stoll(line.substr(k + key.size() + 2));
}

bool WaitStarted(const Child& c, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (Slurp(c.log).find(", front end ") != std::string::npos) return true;
    int st = 0;
    if (waitpid(c.pid, &st, WNOHANG) == c.pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// The board's --record while it runs (it grows as REC.partial and is renamed to REC at the end).
long LastRecordedSample(const std::string& rec) {
  std::ifstream f(std::filesystem::exists(rec + ".partial") ? rec + ".partial" : rec);
  std::string line, last;
  while (std::getline(f, line)) {
    if (std::count(line.begin(), line.end(), ',') == 21) last = line;
  }
  if (last.empty() || last[0] == 's') return -1;
  return std::stol(last);
}

double CpuSeconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto r = s.rfind(')');
  std::stringstream ss(s.substr(r + 2));
  std::string tok;
  std::vector<std::string> v;
  while (ss >> tok) v.push_back(tok);
  // fields after the comm: state(0) ... utime(11) stime(12)
  return (std::stod(v[11]) + std::stod(v[12])) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

enum class Transport { kSerial, kCan };

struct RunCfg {
  Transport t = Transport::kSerial;
  FaultConfig faults;
  int samples = 2000;      // board samples
  int rt_steps = 0;        // 0: samples - predicted lost measurements
  int wait_ms = 100;       // the board's per-exchange deadline
  bool terminate_rt = false;  // SIGTERM svoc-rt after the board ended (cable-pull case)
  // Called while both run (the proxy / gateway, svoc-rt's pid, the board's record path).
  std::function<void(FaultProxyBase&, pid_t, const std::string&)> during;
};

struct RunResult {
  int rc_rt = -1, rc_emu = -1;
  std::string rt_out, emu_out, dir;
  std::vector<BoardRow> board;
  std::map<std::int64_t, svoc_lcm::telemetry_t> telem;
  DirCounts c2b, b2c;
  std::vector<FaultEvent> events;
  std::int64_t last_ok[2][16];
};

// Frames of direction `d` lost with these actions that the receiver can see as a rolling-counter gap
// (an intact frame of the same kind followed them).
std::int64_t SeenLost(const RunResult& r, LinkDir d, std::initializer_list<FaultAction> acts) {
  std::int64_t n = 0;
  for (const auto& e : r.events) {
    if (e.dir != d || std::find(acts.begin(), acts.end(), e.action) == acts.end()) continue;
    n += static_cast<std::int64_t>(e.index) < r.last_ok[static_cast<int>(d)][e.kind & 0x0F];
  }
  return n;
}

// A priori: the indices of `kind` frames in `dir` the configuration delays; none may be consecutive
// (two frames held behind the same later one are released in order and the second one then counts
// as a resynchronisation, see the rolling-counter rule).
void AssertNoConsecutiveDelays(const FaultConfig& f, LinkDir dir, std::uint8_t kind, int n) {
  for (int k = 0; k + 1 < n; ++k) {
    ASSERT_FALSE(Decide(f, dir, kind, static_cast<std::uint64_t>(k)) == FaultAction::kDelay &&
                 Decide(f, dir, kind, static_cast<std::uint64_t>(k + 1)) == FaultAction::kDelay)
        << "seed " << f.seed << " delays frames " << k << " and " << k + 1 << ": choose another seed";
  }
}

// Measurements a fault configuration keeps from svoc-rt (index == sample for measurements).
std::set<std::int64_t> PredictLostMeas(const FaultConfig& f, int samples) {
  std::set<std::int64_t> s;
  for (int k = 0; k < samples; ++k) {
    const FaultAction a = Decide(f, LinkDir::kBoardToCtrl, fkind::kMeas, static_cast<std::uint64_t>(k));
    if (a != FaultAction::kForward && a != FaultAction::kDuplicate) s.insert(k);
  }
  return s;
}

RunResult RunLinkOnce(const RunCfg& rc, const std::string& name) {
  RunResult r;
  r.dir = TmpDir(name);
  const std::string rec = r.dir + "/board.csv";
  const int steps = rc.rt_steps > 0 ? rc.rt_steps
                                    : rc.samples - static_cast<int>(PredictLostMeas(rc.faults, rc.samples).size());
  std::vector<std::string> rt = {SVOC_RT_BIN, "-s", kScenario, "--log", r.dir + "/rt.lcmlog", "--ops-url", "memq://",
                                 "--steps", std::to_string(rc.terminate_rt ? 100000000 : steps)};
  std::vector<std::string> emu = {SVOC_BOARD_EMU_BIN, "--config", kRoot + "/config/svoc.toml", "-s", kScenario,
                                  "--samples", std::to_string(rc.samples), "--wait-ms", std::to_string(rc.wait_ms),
                                  "--record", rec};
  std::unique_ptr<FaultProxyBase> proxy;
  std::string err;
  if (rc.t == Transport::kSerial) {
    auto p = std::make_unique<SerialFaultProxy>(rc.faults, r.dir + "/ctrl_tty");
    EXPECT_TRUE(p->Start(&err)) << err;
    rt.insert(rt.end(), {"--frontend", "serial", "--serial-dev", p->ctrl_link(), "--no-budget"});
    emu.insert(emu.end(), {"--serial-fd", std::to_string(p->board_fd())});
    proxy = std::move(p);
  } else {
    auto g = std::make_unique<CanFaultGateway>(rc.faults, "vcan0", "vcan1");
    EXPECT_TRUE(g->Start(&err)) << err;
    rt.insert(rt.end(), {"--frontend", "can", "--can-if", "vcan0", "--can-variant", "fd"});
    emu.insert(emu.end(), {"--can", "vcan1", "--variant", "fd"});
    proxy = std::move(g);
  }
  Child c_rt = Spawn(rt, r.dir + "/rt.out");
  const bool started = WaitStarted(c_rt, 60.0);
  EXPECT_TRUE(started) << Slurp(c_rt.log);
  if (!started) kill(c_rt.pid, SIGKILL);
  if (rc.t == Transport::kSerial) {
    auto* p = static_cast<SerialFaultProxy*>(proxy.get());
    fcntl(p->board_fd(), F_SETFD, 0);  // inherited by the emulator only
  }
  Child c_emu = Spawn(emu, r.dir + "/emu.out");
  if (rc.t == Transport::kSerial) static_cast<SerialFaultProxy*>(proxy.get())->CloseBoardFdCopy();
  if (rc.during) rc.during(*proxy, c_rt.pid, rec);
  r.rc_emu = Wait(c_emu);
  if (rc.terminate_rt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    kill(c_rt.pid, SIGTERM);
  } else {
    // svoc-rt stops after its predicted number of samples; if a prediction were wrong it would wait
    // for measurements that never come: give it 10 s, then fail loudly.
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    int st = 0;
    while (waitpid(c_rt.pid, &st, WNOHANG) == 0 && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (kill(c_rt.pid, 0) == 0) {
      ADD_FAILURE() << "svoc-rt did not finish its " << steps << " samples";
      kill(c_rt.pid, SIGTERM);
    } else {
      r.rc_rt = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
  }
  if (r.rc_rt < 0) r.rc_rt = Wait(c_rt);
  proxy->Stop();
  r.c2b = proxy->counts(LinkDir::kCtrlToBoard);
  r.b2c = proxy->counts(LinkDir::kBoardToCtrl);
  r.events = proxy->events();
  for (int d = 0; d < 2; ++d) {
    for (int k = 0; k < 16; ++k) r.last_ok[d][k] = proxy->last_ok_index(static_cast<LinkDir>(d), static_cast<std::uint8_t>(k));
  }
  r.rt_out = Slurp(c_rt.log);
  r.emu_out = Slurp(c_emu.log);
  r.board = ReadBoard(rec);
  r.telem = ReadTelemetry(r.dir + "/rt.lcmlog");
  std::printf("[%s] proxy c2b: frames %llu dropped %llu corrupted %llu duplicated %llu delayed %llu staled %llu "
              "unplugged %llu | b2c: frames %llu dropped %llu corrupted %llu duplicated %llu delayed %llu staled %llu "
              "unplugged %llu\n%s%s",
              name.c_str(), (unsigned long long)r.c2b.frames, (unsigned long long)r.c2b.dropped,
              (unsigned long long)r.c2b.corrupted, (unsigned long long)r.c2b.duplicated,
              (unsigned long long)r.c2b.delayed, (unsigned long long)r.c2b.staled, (unsigned long long)r.c2b.unplugged,
              (unsigned long long)r.b2c.frames, (unsigned long long)r.b2c.dropped, (unsigned long long)r.b2c.corrupted,
              (unsigned long long)r.b2c.duplicated, (unsigned long long)r.b2c.delayed, (unsigned long long)r.b2c.staled,
              (unsigned long long)r.b2c.unplugged, r.rt_out.c_str(), r.emu_out.c_str());
  return r;
}

// A counter `key=N` of a summary line (0 if absent).
std::uint64_t SummaryCounter(const std::string& out, const std::string& key) {
  const auto at = out.find(" " + key + "=");
  return at == std::string::npos ? 0 : std::stoull(out.substr(at + key.size() + 2));
}

// One run of the link, judged only if the host kept up. Every expectation above assumes that svoc-rt
// answers each measurement within the board's deadline (--wait-ms) unless the proxy took a frame
// away. A host that stalls svoc-rt (or the proxy) longer than that (seen on the shared 2-core host
// under parallel builds: one 100 ms step) makes the board give up and send the next measurement, and
// svoc-rt then finds two measurements and steps only the newer one: `rx_dropped` > 0 in its summary.
// No configured fault does that (a dropped or corrupted measurement never reaches svoc-rt, so none
// is superseded), so rx_dropped > 0 means the run did not test the link: it is run again with the
// same seed (the same faults), at most kAttempts times, and every expectation is judged on the run
// kept. A run that stalls in every attempt fails, saying so.
constexpr int kAttempts = 3;
RunResult RunLink(const RunCfg& rc, const std::string& name) {
  for (int attempt = 1;; ++attempt) {
    ::testing::TestPartResultArray failures;
    RunResult r;
    {
      ::testing::ScopedFakeTestPartResultReporter intercept(
          ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
      r = RunLinkOnce(rc, name);
    }
    const std::uint64_t superseded = SummaryCounter(r.rt_out, "rx_dropped");
    if (superseded == 0 || attempt == kAttempts) {
      for (int i = 0; i < failures.size(); ++i) {
        const ::testing::TestPartResult& f = failures.GetTestPartResult(i);
        ADD_FAILURE_AT(f.file_name() ? f.file_name() : "?", f.line_number()) << f.message();
      }
      EXPECT_EQ(superseded, 0u) << "the host stalled svoc-rt past the board's " << rc.wait_ms << " ms deadline in all "
                                << kAttempts << " attempts: the link was not tested";
      return r;
    }
    std::printf("[%s] attempt %d not judged: the host stalled svoc-rt past the board's %d ms deadline (%llu "
                "measurements superseded before svoc-rt read them, %d expectations it broke); again, same seed\n",
                name.c_str(), attempt, rc.wait_ms, static_cast<unsigned long long>(superseded), failures.size());
  }
}

// The samples the board must miss: those whose measurement or command the proxy took away.
std::set<std::int64_t> LostExchanges(const RunResult& r) {
  std::set<std::int64_t> s;
  for (const auto& e : r.events) {
    const bool data = e.kind == fkind::kMeas || e.kind == fkind::kCmdVref || e.kind == fkind::kCmdMod;
    if (!data || e.sample < 0) continue;
    if (e.action == FaultAction::kDrop || e.action == FaultAction::kCorrupt || e.action == FaultAction::kDelay ||
        e.action == FaultAction::kStale) {
      s.insert(e.sample);
    }
  }
  return s;
}

int LongestRun(const std::set<std::int64_t>& s) {
  int best = 0, run = 0;
  std::int64_t prev = -10;
  for (auto k : s) {
    run = k == prev + 1 ? run + 1 : 1;
    best = std::max(best, run);
    prev = k;
  }
  return best;
}

// 4-sigma binomial band around fraction x n.
void ExpectFraction(std::uint64_t count, std::uint64_t n, double p, const char* what) {
  const double mu = p * static_cast<double>(n), sd = std::sqrt(static_cast<double>(n) * p * (1 - p));
  EXPECT_GE(static_cast<double>(count), mu - 4 * sd - 1) << what << ": " << count << " of " << n;
  EXPECT_LE(static_cast<double>(count), mu + 4 * sd + 1) << what << ": " << count << " of " << n;
  std::printf("%s: %llu of %llu frames (expected %.1f +- %.1f)\n", what, (unsigned long long)count,
              (unsigned long long)n, mu, 4 * sd);
}

// The board applied exactly the commands svoc-rt sent (quantised), and nothing else.
void ExpectAppliedEqualsSent(const RunResult& r) {
  std::size_t applied = 0, mismatched = 0;
  long first_bad = -1;
  for (const auto& b : r.board) {
    if (!b.cmd_ok) continue;
    ++applied;
    const auto it = r.telem.find(b.sample);
    bool bad = it == r.telem.end();
    if (!bad) {
      for (int k = 0; k < 3; ++k) bad |= std::abs(b.cmd[k] - it->second.v_inv_ref_v[k]) > kQV / 2 + 1e-9;
      bad |= b.cmd_gate != (it->second.gates_enabled ? 1 : 0);
    }
    if (bad && first_bad < 0) first_bad = b.sample;
    mismatched += bad;
  }
  EXPECT_EQ(mismatched, 0u) << "first command the board applied that svoc-rt did not send: sample " << first_bad;
  EXPECT_GT(applied, 0u);
  std::printf("board applied %zu commands, %zu differ from what svoc-rt sent\n", applied, mismatched);
}

void ExpectMissedExactly(const RunResult& r, const std::set<std::int64_t>& lost) {
  std::set<std::int64_t> missed;
  for (const auto& b : r.board) {
    if (!b.cmd_ok) missed.insert(b.sample);
  }
  EXPECT_EQ(missed, lost) << "board missed " << missed.size() << " samples, the proxy took " << lost.size();
}

const std::string kEmuDec = "svoc-board-emu: decoder";
const std::string kRtLink = "svoc-rt: link";

// ---------------- serial ----------------

TEST(LinkFaults, SerialCorruptedFramesAreCaughtByTheCrcAndNeverApplied) {
  RunCfg c;
  c.faults.seed = 7;
  for (auto& d : c.faults.dir) d.corrupt = 0.02;  // 2 % of all frames, each direction
  const RunResult r = RunLink(c, "serial_corrupt");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 0);
  ASSERT_EQ(r.board.size(), 2000u);
  ExpectFraction(r.c2b.corrupted, r.c2b.frames, 0.02, "c2b corrupted");
  ExpectFraction(r.b2c.corrupted, r.b2c.frames, 0.02, "b2c corrupted");
  // The predicted measurements are the ones the proxy corrupted.
  std::set<std::int64_t> meas;
  for (const auto& e : r.events) {
    if (e.dir == LinkDir::kBoardToCtrl && e.kind == fkind::kMeas) meas.insert(e.sample);
  }
  EXPECT_EQ(meas, PredictLostMeas(c.faults, c.samples));
  // Every corrupted frame is rejected once by the receiver's CRC / COBS check, and leaves one gap.
  auto rejected = [](const std::string& out, const std::string& pre) {
    return Field(out, pre, "crc_errors") + Field(out, pre, "framing_errors") + Field(out, pre, "bad_length") +
           std::max<std::int64_t>(0, Field(out, pre, "unknown_type"));
  };
  EXPECT_EQ(rejected(r.emu_out, kEmuDec), static_cast<std::int64_t>(r.c2b.corrupted));
  EXPECT_EQ(rejected(r.rt_out, kRtLink), static_cast<std::int64_t>(r.b2c.corrupted));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "lost_frames"), SeenLost(r, LinkDir::kCtrlToBoard, {FaultAction::kCorrupt}));
  EXPECT_EQ(Field(r.rt_out, kRtLink, "lost_frames"), SeenLost(r, LinkDir::kBoardToCtrl, {FaultAction::kCorrupt}));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "repeated") + Field(r.emu_out, kEmuDec, "bad_counter"), 0);
  const std::set<std::int64_t> lost = LostExchanges(r);
  ExpectMissedExactly(r, lost);
  ExpectAppliedEqualsSent(r);
  // Policy: isolated losses (the seed gives no run of N_miss) -> no trip anywhere.
  ASSERT_LT(LongestRun(lost), kNMiss);
  EXPECT_NE(r.emu_out.find(" 0 late, " + std::to_string(lost.size()) + " missed"), std::string::npos);
  EXPECT_NE(r.emu_out.find(" 0 trips, latched 0"), std::string::npos);
  EXPECT_NE(r.rt_out.find("svoc-rt: controller no trip"), std::string::npos);
}

TEST(LinkFaults, SerialByteStreamBitFlipsNeverApplyACorruptedCommand) {
  RunCfg c;
  c.faults.seed = 11;
  for (auto& d : c.faults.dir) d.byte_flip = 5e-4;  // per byte, not frame aware (may hit a delimiter)
  c.terminate_rt = true;  // a flipped delimiter costs a second frame: the count is bounded, not predicted
  const RunResult r = RunLink(c, "serial_bytes");
  ASSERT_EQ(r.rc_emu, 0);
  ExpectFraction(r.c2b.byte_flips, r.c2b.bytes, 5e-4, "c2b flipped bytes");
  ExpectFraction(r.b2c.byte_flips, r.b2c.bytes, 5e-4, "b2c flipped bytes");
  // Each damaged frame is rejected; a flip may split a frame (a new 0x00) or merge two (a lost 0x00):
  // at most 2 rejections per flipped byte, at least one per damaged frame minus merges.
  const std::int64_t rej_b = Field(r.emu_out, kEmuDec, "crc_errors") + Field(r.emu_out, kEmuDec, "framing_errors") +
                             Field(r.emu_out, kEmuDec, "bad_length") + Field(r.emu_out, kEmuDec, "unknown_type");
  EXPECT_GE(rej_b, 1);
  EXPECT_LE(rej_b, static_cast<std::int64_t>(2 * r.c2b.byte_flips));
  ExpectAppliedEqualsSent(r);
}

TEST(LinkFaults, SerialIsolatedDropsAreCountedWithoutTrip) {
  RunCfg c;
  c.faults.seed = 3;
  for (auto& d : c.faults.dir) d.drop = 0.02;
  const RunResult r = RunLink(c, "serial_drop");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 0);
  ExpectFraction(r.c2b.dropped, r.c2b.frames, 0.02, "c2b dropped");
  ExpectFraction(r.b2c.dropped, r.b2c.frames, 0.02, "b2c dropped");
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "lost_frames"), SeenLost(r, LinkDir::kCtrlToBoard, {FaultAction::kDrop}));
  EXPECT_EQ(Field(r.rt_out, kRtLink, "lost_frames"), SeenLost(r, LinkDir::kBoardToCtrl, {FaultAction::kDrop}));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "crc_errors"), 0);
  const std::set<std::int64_t> lost = LostExchanges(r);
  ASSERT_LT(LongestRun(lost), kNMiss);
  ExpectMissedExactly(r, lost);
  ExpectAppliedEqualsSent(r);
  // The controller counts the missing measurements as gaps (lost_samples), below its trip policy.
  const auto lost_meas = PredictLostMeas(c.faults, c.samples);
  std::int64_t last_rx = 0;
  for (const auto& [k, t] : r.telem) last_rx = std::max(last_rx, k);
  const auto gaps = static_cast<std::int64_t>(std::count_if(lost_meas.begin(), lost_meas.end(), [&](auto k) { return k < last_rx; }));
  EXPECT_NE(r.rt_out.find("lost_samples=" + std::to_string(gaps)), std::string::npos);
  EXPECT_NE(r.emu_out.find(" 0 trips, latched 0"), std::string::npos);
  EXPECT_NE(r.rt_out.find("svoc-rt: controller no trip"), std::string::npos);
}

// A burst of N_miss = 3 dropped commands: the board holds the reference for 2 samples and disables
// the gates in the 3rd (TRIP_CMD_TIMEOUT latched, BOARD_FAULT code 4 reaches svoc-rt).
void CheckCommandBurst(Transport t, int samples, int wait_ms, const char* name) {
  RunCfg c;
  c.t = t;
  c.samples = samples;
  c.wait_ms = wait_ms;
  constexpr int kFirst = 1000;  // the gates are on from sync_s = 0.04 s = sample 800
  c.faults.dir[0].kinds = fkind::kCmds;
  c.faults.dir[0].burst_first = kFirst;
  c.faults.dir[0].burst_len = kNMiss;
  const RunResult r = RunLink(c, name);
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 3) << "svoc-rt ended with the board trip latched";
  ASSERT_EQ(r.board.size(), static_cast<std::size_t>(samples));
  EXPECT_EQ(r.c2b.dropped, static_cast<std::uint64_t>(kNMiss));
  ASSERT_EQ(r.board[kFirst - 1].gates, 1) << "gates not on before the burst";
  EXPECT_EQ(r.board[kFirst - 1].latched, 0);
  for (int k = kFirst; k < kFirst + kNMiss - 1; ++k) {
    EXPECT_EQ(r.board[static_cast<std::size_t>(k)].cmd_ok, 0);
    EXPECT_EQ(r.board[static_cast<std::size_t>(k)].gates, 1) << "held for N_miss - 1 samples: " << k;
  }
  const BoardRow& trip = r.board[kFirst + kNMiss - 1];
  EXPECT_EQ(trip.gates, 0);
  EXPECT_EQ(trip.latched, 1);
  // STATUS is the one sent with the next measurement (BeginSample): the trip bit shows there.
  EXPECT_TRUE(r.board[kFirst + kNMiss].status & (1u << 6)) << "TRIP_CMD_TIMEOUT";
  for (std::size_t k = kFirst + kNMiss - 1; k < r.board.size(); ++k) {
    ASSERT_EQ(r.board[k].gates, 0) << k;
    ASSERT_EQ(r.board[k].latched, 1) << k;
  }
  EXPECT_NE(r.emu_out.find(std::to_string(kNMiss) + " missed"), std::string::npos);
  EXPECT_NE(r.emu_out.find(" 1 trips, latched 1"), std::string::npos);
  EXPECT_GE(Field(r.rt_out, kRtLink, "faults_rx"), 1);
  EXPECT_EQ(Field(r.rt_out, kRtLink, "last_fault_code"), 4);
  // The controller saw every measurement (nothing stale on its side) and mirrors the board's latched
  // trip from the next measurement on (TRIP_LATCHED in its status): trip cause "board", gates off, so
  // the operator reset gives the board the GATE_ENABLE 0 -> 1 edge that re-arms it.
  EXPECT_NE(r.rt_out.find("svoc-rt: controller board trip"), std::string::npos) << r.rt_out;
  EXPECT_NE(r.rt_out.find("bad_input_samples=0 lost_samples=0"), std::string::npos) << r.rt_out;
  std::printf("[%s] last command at sample %d, gates off from sample %d (detection %d samples = %.0f us)\n", name,
              kFirst - 1, kFirst + kNMiss - 1, kNMiss, kNMiss * 50.0);
}

TEST(LinkFaults, SerialBurstOfThreeDroppedCommandsDisablesTheBoardGates) {
  CheckCommandBurst(Transport::kSerial, 1500, 1000, "serial_cmd_burst");
}

// A burst of 3 lost measurements: the board misses the 3 exchanges and trips; the controller counts
// a gap of 3 (lost_samples) and trips on its measurement watchdog: in lock-step the board waits
// wait_ms = 1 s for each of the 3 commands, so svoc-rt hears nothing for 3 s > [rt]
// lockstep_meas_timeout_ms = 2 s (on the wall clock the same burst is 3 periods = meas_timeout_periods).
TEST(LinkFaults, SerialBurstOfThreeLostMeasurementsTripsTheBoardAndIsAGapAtTheController) {
  RunCfg c;
  c.samples = 1500;
  c.wait_ms = 1000;  // only the 3 intended misses: a long deadline keeps a stalled host from adding one
  c.faults.dir[1].kinds = fkind::Bit(fkind::kMeas);
  c.faults.dir[1].burst_first = 1000;
  c.faults.dir[1].burst_len = 3;
  const RunResult r = RunLink(c, "serial_meas_burst");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 3) << "svoc-rt ended with the measurement-timeout trip latched";
  EXPECT_EQ(r.b2c.dropped, 3u);
  EXPECT_EQ(r.board[1002].latched, 1);
  EXPECT_EQ(r.board[1002].gates, 0);
  EXPECT_EQ(r.board[1001].gates, 1);
  EXPECT_NE(r.emu_out.find(" 1 trips, latched 1"), std::string::npos);
  EXPECT_EQ(r.telem.count(1000) + r.telem.count(1001) + r.telem.count(1002), 0u);
  EXPECT_EQ(Field(r.rt_out, "svoc-rt: summary", "gaps"), 1);
  EXPECT_NE(r.rt_out.find("svoc-rt: controller measurement timeout trip"), std::string::npos) << r.rt_out;
  // (lost_samples stays 0: the controller latched the trip before the gap arrived; the front end
  // counted it: gaps = 1 above.)
  EXPECT_NE(r.rt_out.find("bad_input_samples=0"), std::string::npos) << r.rt_out;
}

// A board whose sample counter is stuck (the proxy re-stamps 3 measurements with the previous sample,
// fresh rolling counter, valid CRC): the controller holds its outputs and trips "stale measurements"
// at the 3rd repeated sample (max_bad_samples = 3); the board, whose commands now answer an old
// sample, misses the same 3 exchanges and trips too.
void CheckStuckBoard(Transport t, int samples, int wait_ms, const char* name) {
  RunCfg c;
  c.t = t;
  c.samples = samples;
  c.wait_ms = wait_ms;
  c.faults.dir[1].kinds = fkind::Bit(fkind::kMeas);
  c.faults.dir[1].burst_first = 1000;
  c.faults.dir[1].burst_len = kMaxBadSamples;
  c.faults.dir[1].burst_action = FaultAction::kStale;
  const RunResult r = RunLink(c, name);
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 3) << "svoc-rt ended with the stale-measurements trip latched";
  EXPECT_EQ(r.b2c.staled, static_cast<std::uint64_t>(kMaxBadSamples));
  EXPECT_NE(r.rt_out.find("svoc-rt: controller stale measurements trip: consecutive bad samples = 3 samples reached "
                          "the limit of 3 samples at sample 999"),
            std::string::npos);
  EXPECT_NE(r.rt_out.find("bad_input_samples=3 lost_samples=0"), std::string::npos);  // tripped: gaps no longer counted
  EXPECT_EQ(Field(r.rt_out, "svoc-rt: summary", "duplicates"), kMaxBadSamples);
  // Detection: the trip is in force for the first fresh sample after the 3 stale ones.
  ASSERT_TRUE(r.telem.count(999) && r.telem.count(1003));
  EXPECT_TRUE(r.telem.at(999).gates_enabled);
  EXPECT_EQ(r.telem.at(999).mode, 1);
  EXPECT_EQ(r.telem.at(1003).mode, 2);  // kTripped
  EXPECT_FALSE(r.telem.at(1003).gates_enabled);
  EXPECT_EQ(r.board[1002].latched, 1);
  EXPECT_EQ(r.board[1001].gates, 1);
  EXPECT_NE(r.emu_out.find(" 3 late, 3 missed"), std::string::npos);
  for (std::size_t k = 1003; k < r.board.size(); ++k) ASSERT_EQ(r.board[k].cmd_gate, 0) << k;
}

TEST(LinkFaults, SerialStuckBoardSampleCounterTripsTheControllerStale) {
  CheckStuckBoard(Transport::kSerial, 1500, 1000, "serial_stale");
}

TEST(LinkFaults, SerialDuplicatesAreRejectedAsRepeatedWithoutTrip) {
  RunCfg c;
  c.faults.seed = 5;
  for (auto& d : c.faults.dir) d.duplicate = 0.02;
  const RunResult r = RunLink(c, "serial_dup");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 0);
  ExpectFraction(r.c2b.duplicated, r.c2b.frames, 0.02, "c2b duplicated");
  ExpectFraction(r.b2c.duplicated, r.b2c.frames, 0.02, "b2c duplicated");
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "repeated"), static_cast<std::int64_t>(r.c2b.duplicated));
  EXPECT_EQ(Field(r.rt_out, kRtLink, "repeated"), static_cast<std::int64_t>(r.b2c.duplicated));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "lost_frames"), 0);
  EXPECT_EQ(r.telem.size(), 2000u);  // every sample stepped exactly once
  EXPECT_NE(r.emu_out.find("2000 commands ok, 0 late, 0 missed"), std::string::npos);
  EXPECT_NE(r.emu_out.find(" 0 trips, latched 0"), std::string::npos);
  EXPECT_NE(r.rt_out.find("svoc-rt: controller no trip; bad_input_samples=0 lost_samples=0"), std::string::npos);
  ExpectAppliedEqualsSent(r);
}

// A command held back behind the next one (reordering): the board misses its sample, accepts the
// next (one rolling-counter gap) and rejects the old one when it arrives (bad_counter).
TEST(LinkFaults, SerialReorderedCommandsAreRejectedAsOutOfOrder) {
  RunCfg c;
  c.faults.seed = 9;
  c.faults.dir[0].kinds = fkind::kCmds;
  c.faults.dir[0].delay = 0.02;
  c.faults.dir[0].delay_frames = 1;
  AssertNoConsecutiveDelays(c.faults, LinkDir::kCtrlToBoard, fkind::kCmdVref, c.samples);
  const RunResult r = RunLink(c, "serial_reorder");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 0);
  ExpectFraction(r.c2b.delayed, 2000, 0.02, "c2b commands delayed");
  const std::set<std::int64_t> lost = LostExchanges(r);
  ASSERT_LT(LongestRun(lost), kNMiss);
  // A delayed command is released (and rejected as old) behind the next one; the last of the run may
  // still be held when the board ends.
  const std::int64_t seen = SeenLost(r, LinkDir::kCtrlToBoard, {FaultAction::kDelay});
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "bad_counter"), seen);
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "lost_frames"), seen);
  ExpectMissedExactly(r, lost);
  ExpectAppliedEqualsSent(r);
  EXPECT_NE(r.emu_out.find(" 0 trips, latched 0"), std::string::npos);
}

// Cable pulled: the controller-side pty master closes mid-run for 300 ms, then a new pty appears at the
// same path. svoc-rt detects the hang-up, keeps its loop alive without spinning, reopens the device;
// the board disables its gates within N_miss exchanges; the link carries commands again afterwards.
TEST(LinkFaults, SerialCablePulledAndReconnected) {
  RunCfg c;
  c.samples = 1600;
  c.wait_ms = 20;
  c.terminate_rt = true;
  double cpu = -1;
  long pulled_at = -1;
  c.during = [&](FaultProxyBase& p, pid_t rt, const std::string& rec) {
    auto& sp = static_cast<SerialFaultProxy&>(p);
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (LastRecordedSample(rec) < 1000 && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    sp.Unplug();
    pulled_at = LastRecordedSample(rec);
    const double c0 = CpuSeconds(rt);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    cpu = (CpuSeconds(rt) - c0) / 0.3;
    ASSERT_TRUE(sp.Plug());
  };
  const RunResult r = RunLink(c, "serial_pull");
  ASSERT_EQ(r.rc_emu, 0);
  EXPECT_EQ(r.rc_rt, 1) << "stopped by SIGTERM before --steps: exit 1, not a crash";
  std::printf("cable pulled at board sample ~%ld; svoc-rt CPU while unplugged %.1f %%\n", pulled_at, 100 * cpu);
  EXPECT_LT(cpu, 0.5) << "svoc-rt spins while the cable is pulled";
  EXPECT_EQ(Field(r.rt_out, kRtLink, "hangups"), 1);
  EXPECT_EQ(Field(r.rt_out, kRtLink, "reopens"), 1);
  EXPECT_GT(r.b2c.unplugged, 0u);
  // The board: gates off and latched within N_miss samples of its last command before the pull.
  long last_ok = -1, off = -1;
  for (const auto& b : r.board) {
    if (b.sample >= pulled_at - 5 && b.cmd_ok && off < 0) last_ok = b.sample;
    if (last_ok >= 0 && !b.cmd_ok && off < 0 && b.latched) off = b.sample;
    if (off >= 0) break;
  }
  ASSERT_GE(last_ok, 0);
  ASSERT_GE(off, 0);
  EXPECT_EQ(off - last_ok, kNMiss) << "gates off " << (off - last_ok) << " samples after the last command";
  EXPECT_EQ(r.board[static_cast<std::size_t>(off)].gates, 0);
  // After the reconnect commands are accepted again (gates stay off: latched until the operator).
  std::size_t ok_after = 0;
  for (const auto& b : r.board) ok_after += b.sample > off + 50 && b.cmd_ok;
  EXPECT_GT(ok_after, 100u);
  EXPECT_EQ(r.board.back().gates, 0);
  std::printf("board: last command before the pull at sample %ld, gates off at %ld, %zu commands accepted after the "
              "reconnect\n", last_ok, off, ok_after);
}

// ---------------- CAN (vcan, inside the VM) ----------------

// "Corruption" on CAN: the bus discards the frame and every node sees an error frame (see
// faulty_link.hpp: vcan has no CRC, a flipped payload bit would be undetectable by the protocol).
TEST(LinkFaults, CanCorruptionIsAnErrorFrameAndALostFrame) {
  RunCfg c;
  c.t = Transport::kCan;
  c.samples = 1200;
  c.wait_ms = 1000;  // TCG in the VM stalls for hundreds of ms at times
  c.faults.seed = 13;
  for (auto& d : c.faults.dir) d.corrupt = 0.01;
  const RunResult r = RunLink(c, "can_corrupt");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 0);
  ExpectFraction(r.c2b.corrupted, r.c2b.frames, 0.01, "c2b corrupted");
  ExpectFraction(r.b2c.corrupted, r.b2c.frames, 0.01, "b2c corrupted");
  EXPECT_EQ(r.c2b.error_frames + r.b2c.error_frames, 2 * (r.c2b.corrupted + r.b2c.corrupted));
  // svoc-rt sees every error frame on its bus and the rolling-counter gap of every lost frame.
  EXPECT_EQ(Field(r.rt_out, kRtLink, "bus_errors"), static_cast<std::int64_t>(r.c2b.corrupted + r.b2c.corrupted));
  EXPECT_EQ(Field(r.rt_out, kRtLink, "lost_frames"), SeenLost(r, LinkDir::kBoardToCtrl, {FaultAction::kCorrupt}));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "lost_frames"), SeenLost(r, LinkDir::kCtrlToBoard, {FaultAction::kCorrupt}));
  const std::set<std::int64_t> lost = LostExchanges(r);
  ASSERT_LT(LongestRun(lost), kNMiss);
  ExpectMissedExactly(r, lost);
  ExpectAppliedEqualsSent(r);
  EXPECT_NE(r.emu_out.find(" 0 trips, latched 0"), std::string::npos);
  EXPECT_NE(r.rt_out.find("svoc-rt: controller no trip"), std::string::npos);
}

TEST(LinkFaults, CanIsolatedDropsDuplicatesAndReorderingAreCountedWithoutTrip) {
  RunCfg c;
  c.t = Transport::kCan;
  c.samples = 1200;
  c.wait_ms = 1000;
  c.faults.seed = 17;
  c.faults.dir[0].kinds = fkind::kCmds;
  c.faults.dir[0].drop = 0.01;
  c.faults.dir[0].duplicate = 0.01;
  c.faults.dir[0].delay = 0.01;
  c.faults.dir[1].kinds = fkind::Bit(fkind::kMeas);
  c.faults.dir[1].drop = 0.01;
  c.faults.dir[1].duplicate = 0.01;
  AssertNoConsecutiveDelays(c.faults, LinkDir::kCtrlToBoard, fkind::kCmdVref, c.samples);
  const RunResult r = RunLink(c, "can_mixed");
  ASSERT_EQ(r.rc_emu, 0);
  ASSERT_EQ(r.rc_rt, 0);
  const std::set<std::int64_t> lost = LostExchanges(r);
  ASSERT_LT(LongestRun(lost), kNMiss);
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "repeated"), static_cast<std::int64_t>(r.c2b.duplicated));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "bad_counter"), SeenLost(r, LinkDir::kCtrlToBoard, {FaultAction::kDelay}));
  EXPECT_EQ(Field(r.emu_out, kEmuDec, "lost_frames"),
            SeenLost(r, LinkDir::kCtrlToBoard, {FaultAction::kDrop, FaultAction::kDelay}));
  EXPECT_EQ(Field(r.rt_out, kRtLink, "repeated"), static_cast<std::int64_t>(r.b2c.duplicated));
  EXPECT_EQ(Field(r.rt_out, kRtLink, "lost_frames"), SeenLost(r, LinkDir::kBoardToCtrl, {FaultAction::kDrop}));
  ExpectMissedExactly(r, lost);
  ExpectAppliedEqualsSent(r);
  EXPECT_NE(r.emu_out.find(" 0 trips, latched 0"), std::string::npos);
  EXPECT_NE(r.rt_out.find("svoc-rt: controller no trip"), std::string::npos);
}

TEST(LinkFaults, CanBurstOfThreeDroppedCommandsDisablesTheBoardGates) {
  CheckCommandBurst(Transport::kCan, 1200, 2000, "can_cmd_burst");
}

TEST(LinkFaults, CanStuckBoardSampleCounterTripsTheControllerStale) {
  CheckStuckBoard(Transport::kCan, 1200, 2000, "can_stale");
}

// Bus-off at the controller's interface: the error frame is reported, the interface is off the bus
// for 200 ms (down, like a controller waiting restart-ms), then restarted. The board (behind the
// gateway) misses the commands and disables its gates within N_miss samples; after the restart the
// link carries measurements and commands again.
TEST(LinkFaults, CanBusOffAndInterfaceDownRecover) {
  RunCfg c;
  c.t = Transport::kCan;
  // The interface goes down once the recorder has seen sample 1000; under emulation the
  // board runs on for a few hundred samples while `ip link` forks, so the run is long enough
  // for >100 commands after the restart even if the link went down as late as sample ~1700.
  c.samples = 2000;
  c.wait_ms = 100;
  c.terminate_rt = true;
  long down_at = -1;
  c.during = [&](FaultProxyBase& p, pid_t, const std::string& rec) {
    auto& g = static_cast<CanFaultGateway&>(p);
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(300);
    while (LastRecordedSample(rec) < 1000 && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    const std::uint8_t none[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    ASSERT_TRUE(g.InjectError("vcan0", 0x40 /* CAN_ERR_BUSOFF */, none));
    ASSERT_EQ(std::system("ip link set vcan0 down"), 0);
    down_at = LastRecordedSample(rec);
    std::this_thread::sleep_for(std::chrono::milliseconds(600));  // > N_miss x the board's 100 ms deadline
    ASSERT_EQ(std::system("ip link set vcan0 up"), 0);
    ASSERT_TRUE(g.InjectError("vcan0", 0x100 /* CAN_ERR_RESTARTED */, none));
  };
  const RunResult r = RunLink(c, "can_busoff");
  ASSERT_EQ(r.rc_emu, 0);
  EXPECT_EQ(r.rc_rt, 1) << "stopped by SIGTERM before --steps: exit 1, not a crash";
  EXPECT_EQ(Field(r.rt_out, kRtLink, "bus_off"), 1);
  EXPECT_EQ(Field(r.rt_out, kRtLink, "restarted"), 1);
  EXPECT_GE(Field(r.rt_out, kRtLink, "iface_down_events"), 1);
  // The board's trip: latched 0 -> 1 after the interface went down, N_miss samples after its last command.
  long last_ok = -1, off = -1;
  for (std::size_t k = 1; k < r.board.size() && off < 0; ++k) {
    if (r.board[k].sample >= down_at - 5 && r.board[k].latched && !r.board[k - 1].latched) off = r.board[k].sample;
  }
  ASSERT_GE(off, 0) << "the board never tripped";
  ASSERT_LT(off, static_cast<long>(c.samples) - 200) << "the link went down too late to see it recover";
  for (const auto& b : r.board) {
    if (b.sample < off && b.cmd_ok) last_ok = b.sample;
  }
  EXPECT_EQ(off - last_ok, kNMiss);
  EXPECT_EQ(r.board[static_cast<std::size_t>(off)].gates, 0);
  std::size_t ok_after = 0;
  for (const auto& b : r.board) ok_after += b.sample > off + 50 && b.cmd_ok;
  EXPECT_GT(ok_after, 100u);
  std::printf("interface down at board sample ~%ld: last command %ld, gates off at %ld, %zu commands after the "
              "restart\n", down_at, last_ok, off, ok_after);
}

}  // namespace
}  // namespace svoc::test
