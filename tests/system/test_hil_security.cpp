// What a hostile host on the LCM bus can do to a running HIL, and what it must not be able to do
// (docs/HIL.md "Security", docs/RELIABILITY.md "Security"). Real svoc-plant + svoc-rt processes over
// LCM udpm, inside scripts/netns.sh (a private network namespace: nothing reaches any address but
// loopback); this process plays the attacker with forged packets and messages.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <limits>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/measurement_t.hpp>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "tests/support/auth_test_util.hpp"
#include "tests/support/hil_test_util.hpp"

namespace svoc::test {
namespace {

const std::string kOps = "udpm://239.255.76.67:7668?ttl=0";
const std::string kControl = "udpm://239.255.76.67:7667?ttl=0";
using Clock = std::chrono::steady_clock;

// Resident set size of a process, KiB (/proc/PID/status VmRSS); -1 if gone.
long RssKb(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// Still running (an exited child is left to Wait(): WNOWAIT does not reap it).
bool Alive(pid_t pid) {
  siginfo_t info{};
  return waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == 0;
}

// A steady scenario: P* = 600 W, nominal grid, `seconds` long, no events.
std::string SteadyScenario(const std::string& dir, double seconds) {
  const std::string path = dir + "/steady.toml";
  std::ofstream(path) << "name = \"steady\"\ndescription = \"600 W, nominal grid\"\nduration_s = " << seconds
                      << "\n[load]\nenabled = false\n[initial]\np_total_w = 600.0\n";
  return path;
}

// What this process sees on the ops bus.
struct Watch {
  svoc_lcm::status_t rt{}, plant{};
  int rt_count = 0, plant_count = 0;
  std::vector<svoc_lcm::telemetry_t> telem;
  void StRt(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* m) {
    rt = *m;
    ++rt_count;
  }
  void StPlant(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* m) {
    plant = *m;
    ++plant_count;
  }
  void Tm(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::telemetry_t* m) { telem.push_back(*m); }
};

// svoc-plant and svoc-rt in lock-step, watched on the ops bus.
struct Hil {
  std::string dir;
  std::shared_ptr<const security::Key> key;
  lcm::LCM ops{kOps};
  Watch w;
  Child plant, rt;

  explicit Hil(const std::string& tag) : dir(TmpDir("sec_" + tag)), key(UseTestKey(dir)) {
    ops.subscribe("SVOC_STATUS_RT", &Watch::StRt, &w);
    ops.subscribe("SVOC_STATUS_PLANT", &Watch::StPlant, &w);
    ops.subscribe("SVOC_TELEM", &Watch::Tm, &w);
  }
  void Start(const std::string& scenario, const std::vector<std::string>& rt_extra = {}) {
    plant = Spawn({SVOC_PLANT_BIN, "-s", scenario, "--solver", "exact", "-q"}, dir + "/plant.out");
    std::vector<std::string> rt_argv = {SVOC_RT_BIN, "-s", scenario, "--no-full-telemetry"};
    rt_argv.insert(rt_argv.end(), rt_extra.begin(), rt_extra.end());
    rt = Spawn(rt_argv, dir + "/rt.out");
  }
  void Pump(int ms) {
    const auto until = Clock::now() + std::chrono::milliseconds(ms);
    while (Clock::now() < until) ops.handleTimeout(2);
  }
  // Until svoc-rt's status reports sample >= `sample` (20 s at most).
  bool WaitForSample(std::int64_t sample) {
    const auto until = Clock::now() + std::chrono::seconds(20);
    while (!(w.rt_count > 0 && w.rt.sample >= sample)) {
      if (Clock::now() > until || !Alive(rt.pid)) return false;
      Pump(10);
    }
    return true;
  }
  // Waits for `c` to exit while receiving; its exit code.
  int WaitPumping(const Child& c) {
    int st = 0;
    while (waitpid(c.pid, &st, WNOHANG) != c.pid) Pump(5);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  }
  std::string Logs() const { return "--- plant:\n" + Slurp(dir + "/plant.out") + "--- rt:\n" + Slurp(dir + "/rt.out"); }
  ~Hil() {
    for (const Child* c : {&rt, &plant}) {
      if (c->pid > 0 && Alive(c->pid)) {
        ::kill(c->pid, SIGKILL);
        Wait(*c);
      }
    }
  }
};

// One forged LCM fragment header ("LC03", docs/HIL.md "Security"): the first fragment of a message on
// `channel` that claims `claimed_bytes` in `fragments` fragments, with 64 bytes of payload. Sent from
// a socket of its own (its own source port: LCM keeps one reassembly buffer per source).
void SendForgedFirstFragment(std::uint16_t port, const std::string& channel, std::uint32_t seqno,
                             std::uint32_t claimed_bytes, std::uint16_t fragments) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  const unsigned char ttl = 0;
  ::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  std::vector<std::uint8_t> pkt(20);
  auto be32 = [&](std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) pkt[at + i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
  };
  be32(0, 0x4c433033);  // "LC03"
  be32(4, seqno);
  be32(8, claimed_bytes);
  be32(12, 0);          // fragment offset
  pkt[16] = 0;          // fragment_no = 0 (big-endian u16)
  pkt[17] = 0;
  pkt[18] = static_cast<std::uint8_t>(fragments >> 8);
  pkt[19] = static_cast<std::uint8_t>(fragments);
  pkt.insert(pkt.end(), channel.begin(), channel.end());
  pkt.push_back(0);
  pkt.insert(pkt.end(), 64, 0x5a);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(port);
  ::inet_pton(AF_INET, "239.255.76.67", &to.sin_addr);
  const ssize_t n = ::sendto(fd, pkt.data(), pkt.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  ::close(fd);
  ASSERT_EQ(n, static_cast<ssize_t>(pkt.size()));
}

// Item: LCM fragment flooding. 20 forged first-fragment headers per bus (2.6 KB in all), each
// claiming a 255 MB message, on the channels svoc-rt listens to (SVOC_MEAS on the control bus,
// SVOC_SETPOINT on the ops bus). LCM 1.3.1's own receive path allocates the claimed size on the first
// fragment; with mlockall that was +260 MB of locked RSS and a ~1.5 s stall of the lock-step loop.
// Wanted: RSS within +10 MB, the loop keeps stepping, every fragment counted.
TEST(HilSecurity, AForgedFragmentFloodNeitherGrowsSvocRtsMemoryNorStallsItsLoop) {
  Hil h("flood");
  h.Start(SteadyScenario(h.dir, 60.0));
  ASSERT_TRUE(h.WaitForSample(20000)) << h.Logs();  // 1 s of plant time: warmed up
  h.Pump(300);
  const long rss0 = RssKb(h.rt.pid);
  // The loop's rate before the flood (samples per second of wall time, from its 10 Hz status).
  auto rate_over = [&](int ms, std::int64_t* max_stall_ms) {
    const std::int64_t s0 = h.w.rt.sample;
    const auto t0 = Clock::now();
    std::int64_t last = s0;
    auto last_move = t0;
    *max_stall_ms = 0;
    while (Clock::now() < t0 + std::chrono::milliseconds(ms)) {
      h.Pump(20);
      if (h.w.rt.sample != last) {
        last = h.w.rt.sample;
        last_move = Clock::now();
      }
      *max_stall_ms = std::max<std::int64_t>(
          *max_stall_ms, std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - last_move).count());
    }
    return static_cast<double>(h.w.rt.sample - s0) / (std::chrono::duration<double>(Clock::now() - t0).count());
  };
  std::int64_t stall_before = 0, stall_during = 0;
  const double rate_before = rate_over(1500, &stall_before);
  const auto flood_t0 = Clock::now();
  for (int i = 0; i < 20; ++i) {
    SendForgedFirstFragment(7667, "SVOC_MEAS", 5000u + static_cast<std::uint32_t>(i), 255u << 20, 4096);
    SendForgedFirstFragment(7668, "SVOC_SETPOINT", 6000u + static_cast<std::uint32_t>(i), 255u << 20, 4096);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double rate_during = rate_over(2000, &stall_during);
  const double flood_s = std::chrono::duration<double>(Clock::now() - flood_t0).count();
  h.Pump(500);
  const long rss1 = RssKb(h.rt.pid);
  ASSERT_TRUE(Alive(h.rt.pid)) << h.Logs();
  std::printf("svoc-rt RSS %ld KiB before, %ld KiB after the flood (%+ld KiB); loop %.0f samples/s before, %.0f during "
              "the %.1f s after it; longest time without progress %lld ms before, %lld ms during; fragments "
              "counted %lld\n",
              rss0, rss1, rss1 - rss0, rate_before, rate_during, flood_s, static_cast<long long>(stall_before),
              static_cast<long long>(stall_during), static_cast<long long>(h.w.rt.lcm_fragments_dropped));
  ::testing::Test::RecordProperty("rss_growth_kb", std::to_string(rss1 - rss0));
  ::testing::Test::RecordProperty("rate_before", std::to_string(rate_before));
  ::testing::Test::RecordProperty("rate_during", std::to_string(rate_during));
  EXPECT_LE(rss1 - rss0, 10 * 1024) << "locked memory grew";
  EXPECT_EQ(h.w.rt.lcm_fragments_dropped, 40) << "every forged fragment counted (20 per bus)";
  EXPECT_EQ(h.w.rt.trip_cause, 0) << "the flood must not trip the controller";
  EXPECT_EQ(h.w.rt.state, 1) << "still running";
  EXPECT_GT(rate_during, 0.0);
  ::kill(h.rt.pid, SIGINT);
  Wait(h.rt);
}


// Publishes `st` on SVOC_STATUS_PLANT / _RT as a forger would: unsigned, or signed with `signer`.
void PublishStatus(lcm::LCM& ops, const char* channel, svoc_lcm::status_t st, security::Signer* signer = nullptr) {
  st.utime = security::UtimeNow();
  if (signer) signer->Sign(channel, &st);
  ops.publish(channel, &st);
}

// Item: one unauthenticated SVOC_STATUS_PLANT {role 2, state 3 "finished"} (any host on the bus) stopped
// svoc-rt within 30 ms, silently. Now only a status signed with the bench key ends svoc-rt's run; a
// forged one is rejected and counted, and svoc-rt runs to the end of its scenario and says so.
TEST(HilSecurity, AnUnauthenticatedPlantStatusNeitherStopsNorChangesSvocRt) {
  Hil h("forged_status");
  h.Start(SteadyScenario(h.dir, 3.0));
  ASSERT_TRUE(h.WaitForSample(10000)) << h.Logs();
  const std::int64_t before = h.w.rt.sample;
  const std::int64_t rejected_before = h.w.rt.auth_rejected_unauthenticated;
  for (int i = 0; i < 10; ++i) {
    svoc_lcm::status_t st{};
    st.seq = 1000 + i;
    st.role = 2;
    st.state = i % 2 ? 4 : 3;  // finished / failed
    st.sample = before;
    PublishStatus(h.ops, "SVOC_STATUS_PLANT", st);
    h.Pump(20);
  }
  h.Pump(500);
  ASSERT_TRUE(Alive(h.rt.pid)) << "svoc-rt stopped on a forged plant status\n" << h.Logs();
  EXPECT_EQ(h.w.rt.state, 1);
  EXPECT_GT(h.w.rt.sample, before + 1000) << "still stepping";
  EXPECT_GE(h.w.rt.auth_rejected_unauthenticated - rejected_before, 10) << "every forged status counted";
  EXPECT_EQ(Wait(h.rt), 0) << h.Logs();
  EXPECT_EQ(Wait(h.plant), 0) << h.Logs();
  const std::string out = Slurp(h.dir + "/rt.out");
  EXPECT_NE(out.find("SVOC_STATUS_PLANT REJECTED: unauthenticated"), std::string::npos) << out;
  EXPECT_NE(out.find("svoc-rt: run ended: the scenario's end (60000 samples)"), std::string::npos) << out;
}

// Item: svoc-rt driving the board (serial / CAN) or the loopback plant has no LCM plant: even a
// correctly signed SVOC_STATUS_PLANT must not stop it.
TEST(HilSecurity, SvocRtIgnoresPlantStatusWhenItDrivesNoLcmPlant) {
  Hil h("no_plant");
  security::Signer signer(h.key);
  const std::string sc = SteadyScenario(h.dir, 60.0);
  h.rt = Spawn({SVOC_RT_BIN, "-s", sc, "--frontend", "loopback", "--ops-url", kOps, "--clock", "wallclock",
                "--period-ns", "1000000", "--priority", "0", "--no-full-telemetry"},
               h.dir + "/rt.out");
  const auto until = Clock::now() + std::chrono::seconds(20);
  while (h.w.rt_count < 3 && Clock::now() < until) h.Pump(10);
  ASSERT_GE(h.w.rt_count, 3) << h.Logs();
  for (int i = 0; i < 5; ++i) {
    svoc_lcm::status_t st{};
    st.seq = i;
    st.role = 2;
    st.state = 3;
    PublishStatus(h.ops, "SVOC_STATUS_PLANT", st, &signer);
    st.state = 4;
    PublishStatus(h.ops, "SVOC_STATUS_PLANT", st);
    h.Pump(20);
  }
  h.Pump(500);
  ASSERT_TRUE(Alive(h.rt.pid)) << "svoc-rt (loopback front end) stopped on a plant status\n" << h.Logs();
  ::kill(h.rt.pid, SIGINT);
  Wait(h.rt);
  const std::string out = Slurp(h.dir + "/rt.out");
  EXPECT_NE(out.find("svoc-rt: run ended: signal SIGINT"), std::string::npos) << out;
}

// Item: svoc-plant waited its whole give-up time (10 s) after svoc-rt had announced "failed", then
// printed wall_s=0.000; svoc-rt stopped without saying why. Now each side ends within ~100 ms of the
// other's authenticated announcement, and both say what ended the run.
TEST(HilSecurity, EachSideEndsPromptlyWhenThePeerAnnouncesItsEndAndSaysWhy) {
  // (a) svoc-rt is stopped (SIGTERM, as systemctl stop does): it announces "failed" (its scenario is
  // not done); the plant ends at once.
  {
    Hil h("peer_end_rt");
    h.Start(SteadyScenario(h.dir, 30.0));
    ASSERT_TRUE(h.WaitForSample(10000)) << h.Logs();
    ::kill(h.rt.pid, SIGTERM);
    Wait(h.rt);
    const auto t_rt_end = Clock::now();
    const int rc_plant = Wait(h.plant);
    const double react_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_rt_end).count();
    std::printf("svoc-plant ended %.0f ms after svoc-rt's exit (give-up time 10 s)\n", react_ms);
    ::testing::Test::RecordProperty("plant_reaction_ms", std::to_string(react_ms));
    EXPECT_LT(react_ms, 2000.0) << "the plant waited for its give-up instead of the announced end";
    EXPECT_EQ(rc_plant, 1) << "its scenario did not run to the end";
    const std::string rt_out = Slurp(h.dir + "/rt.out"), plant_out = Slurp(h.dir + "/plant.out");
    EXPECT_NE(rt_out.find("svoc-rt: run ended: signal SIGTERM"), std::string::npos) << rt_out;
    EXPECT_NE(plant_out.find("svoc-plant: run ended: svoc-rt announced the end of its run (failed"), std::string::npos)
        << plant_out;
    EXPECT_EQ(plant_out.find("wall_s=0.000"), std::string::npos) << plant_out;
  }
  // (b) the plant's scenario ends first (svoc-rt asked for more samples): svoc-rt ends at once.
  {
    Hil h("peer_end_plant");
    const std::string sc = SteadyScenario(h.dir, 1.0);
    h.Start(sc, {"--steps", "200000"});
    const int rc_plant = Wait(h.plant);
    const auto t_plant_end = Clock::now();
    Wait(h.rt);
    const double react_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_plant_end).count();
    std::printf("svoc-rt ended %.0f ms after svoc-plant's exit\n", react_ms);
    ::testing::Test::RecordProperty("rt_reaction_ms", std::to_string(react_ms));
    EXPECT_EQ(rc_plant, 0) << h.Logs();
    EXPECT_LT(react_ms, 2000.0);
    const std::string rt_out = Slurp(h.dir + "/rt.out");
    EXPECT_NE(rt_out.find("svoc-rt: run ended: svoc-plant announced the end of its run (finished"), std::string::npos)
        << rt_out;
  }
}


// A man on the control bus: answers each of svoc-plant's measurements with a forged command_t for
// that sample, as fast as it can (racing svoc-rt's answer), for `n` measurements; records the
// largest |i_inv| the plant reported.
struct CommandForger {
  std::array<double, 3> v{};
  bool gates = true;
  int n = 0, answered = 0;
  double max_abs_i = 0.0;
  lcm::LCM ctl{kControl};
  int over_trip = 0, over_trip_unlatched = 0;  // measurements over I_trip = 30 A; of them without TRIP_LATCHED
  void OnMeas(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::measurement_t* m) {
    double peak = 0.0;
    for (double i : m->i_inv_a) peak = std::max(peak, std::fabs(i));
    max_abs_i = std::max(max_abs_i, peak);
    if (peak > 30.0) {
      ++over_trip;
      if (!(m->board_status & (1 << 13))) ++over_trip_unlatched;  // board::status::kTripLatched
    }
    if (answered >= n) return;
    svoc_lcm::command_t c{};
    c.utime = security::UtimeNow();
    c.seq = 1'000'000 + answered;
    c.sample = m->sample;
    c.t_s = m->t_s;
    for (int x = 0; x < 3; ++x) c.v_inv_ref_v[x] = v[x];
    c.gates_enabled = gates;
    ctl.publish("SVOC_CMD", &c);
    ++answered;
  }
  // Runs on its own thread until *done.
  void Run(const std::atomic<bool>* done) {
    ctl.subscribe("SVOC_MEAS", &CommandForger::OnMeas, this);
    while (!done->load()) ctl.handleTimeout(5);
  }
};

// Item: one forged NaN command_t ended the svoc-plant run (the solver failed on it). Now it is
// rejected and counted and the plant keeps its last good command, as the board does.
TEST(HilSecurity, ForgedNaNCommandsAreRejectedCountedAndThePlantRunsOn) {
  Hil h("nan_cmd");
  h.Start(SteadyScenario(h.dir, 2.0));
  ASSERT_TRUE(h.WaitForSample(4000)) << h.Logs();
  CommandForger f;
  f.v = {std::nan(""), 0.0, -std::numeric_limits<double>::infinity()};
  f.n = 2000;
  std::atomic<bool> done{false};
  std::thread t([&] { f.Run(&done); });
  while (f.answered < f.n && Alive(h.plant.pid)) h.Pump(10);
  done = true;
  t.join();
  const int rc_plant = Wait(h.plant);
  Wait(h.rt);
  h.Pump(200);
  EXPECT_EQ(rc_plant, 0) << "a forged NaN command ended the plant's run\n" << h.Logs();
  EXPECT_GT(h.w.plant.commands_rejected, 0) << "the forged commands are counted";
  EXPECT_LE(h.w.plant.commands_rejected, f.answered);
  std::printf("%d NaN commands forged, %lld rejected by svoc-plant\n", f.answered,
              static_cast<long long>(h.w.plant.commands_rejected));
}

// Item: the virtual plant had no overcurrent trip of its own: forged +-1e6 V commands (clamped by the
// bridge to +-v_dc/2) drove 65 A. Now it trips like the board at I_trip = 30 A, latched: every
// measurement above I_trip carries TRIP_LATCHED (the gates are off from that sample on; what the
// current does then is the LCL network's energy against the diode clamp), and the trip is counted.
// Re-arming needs a gate-enable 0 -> 1 edge, which forged commands can give (the control bus is not
// authenticated: docs/HIL.md "Security"), so the attacker can only push the current back up to I_trip.
TEST(HilSecurity, ForgedHugeCommandsTripThePlantsOwnOvercurrentProtection) {
  Hil h("huge_cmd");
  h.Start(SteadyScenario(h.dir, 2.0));
  ASSERT_TRUE(h.WaitForSample(4000)) << h.Logs();
  CommandForger f;
  f.v = {1e6, -1e6, 0.0};
  f.n = 6000;
  std::atomic<bool> done{false};
  std::thread t([&] { f.Run(&done); });
  while (f.answered < f.n && Alive(h.plant.pid)) h.Pump(10);
  h.Pump(300);
  done = true;
  t.join();
  Wait(h.plant);
  Wait(h.rt);
  const std::string plant_out = Slurp(h.dir + "/plant.out");
  std::printf("largest |i_inv| %.1f A under %d forged +-1e6 V commands; %d measurements over 30 A, %d of them "
              "without TRIP_LATCHED; svoc-rt trip cause %d\n%s",
              f.max_abs_i, f.answered, f.over_trip, f.over_trip_unlatched, h.w.rt.trip_cause, plant_out.c_str());
  ::testing::Test::RecordProperty("max_abs_i_a", std::to_string(f.max_abs_i));
  EXPECT_GT(f.over_trip, 0) << "the attack must reach I_trip for this test to mean anything";
  EXPECT_EQ(f.over_trip_unlatched, 0) << "a measurement over I_trip without the plant's latched trip";
  const auto at = plant_out.find("oc_trips=");
  ASSERT_NE(at, std::string::npos) << plant_out;
  EXPECT_GE(std::stoi(plant_out.substr(at + 9)), 1) << plant_out;
  EXPECT_NE(h.w.rt.trip_cause, 0) << "svoc-rt is in the safe state (its own trip 1, or the plant's mirrored as 9)";
}

// Item: one forged measurement with a far-future sample counter (here a burst of 20) fast-forwarded the scenario's setpoint
// schedule (every setpoint event applied at once: after the operator reset the controller ran the
// wrong P*) and made lost_samples 9.2e18. Now a sample more than [rt] stream_restart_samples ahead is
// refused (counted, never stepped): the schedule advances only with stepped samples.
TEST(HilSecurity, AForgedFarFutureMeasurementNeitherAdvancesTheScheduleNorOverflowsTheCounters) {
  Hil h("future");
  const std::string sc = h.dir + "/step.toml";
  std::ofstream(sc) << "name = \"step\"\ndescription = \"600 W, then 300 W at 2 s\"\nduration_s = 3.0\n[load]\nenabled = false\n"
                       "[initial]\np_total_w = 600.0\n[[setpoint]]\nt_s = 2.0\np_total_w = 300.0\n";
  h.Start(sc);
  ASSERT_TRUE(h.WaitForSample(10000)) << h.Logs();
  lcm::LCM ctl(kControl);
  svoc_lcm::measurement_t m{};
  m.utime = security::UtimeNow();
  m.seq = 1;
  m.v_dc_v = 200.0;
  for (int i = 0; i < 20; ++i) {  // 20 of them: the loop keeps only the newest of a burst, so one may be superseded
    m.sample = (std::int64_t{1} << 62) + i;
    m.t_s = static_cast<double>(m.sample) * 50e-6;
    ctl.publish("SVOC_MEAS", &m);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(h.WaitPumping(h.rt), 0) << h.Logs();
  Wait(h.plant);
  h.Pump(200);
  int before = 0, after = 0;
  for (const auto& t : h.w.telem) {
    if (t.t_s < 1.999) {
      EXPECT_DOUBLE_EQ(t.p_target_w[0], 200.0) << "at t = " << t.t_s << " s: the schedule ran ahead";
      ++before;
    } else if (t.t_s >= 2.0) {
      EXPECT_DOUBLE_EQ(t.p_target_w[0], 100.0) << "at t = " << t.t_s << " s";
      ++after;
    }
  }
  EXPECT_GT(before, 1000);
  EXPECT_GT(after, 500);
  EXPECT_EQ(h.w.rt.trip_cause, 0);
  EXPECT_GE(h.w.rt.meas_rejected, 1) << "refused and counted";
  EXPECT_LE(h.w.rt.meas_rejected, 20);
  const std::string out = Slurp(h.dir + "/rt.out");
  const auto at = out.find("lost_samples=");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_LT(std::stod(out.substr(at + 13)), 1000.0) << out;
}

// An undecodable status_t (wrong fingerprint, truncated) printed LCM's "error -1 decoding status_t!!!"
// once per message, without limit. svoc-fault and svoc-rt count them and say so at most once per 10 s.
TEST(HilSecurity, UndecodableStatusIsCountedNotPrintedWithoutEnd) {
  Hil h("garbage_status");
  h.Start(SteadyScenario(h.dir, 3.0));
  ASSERT_TRUE(h.WaitForSample(4000)) << h.Logs();
  Child fault = Spawn({SVOC_FAULT_BIN, "--timeout", "1500ms", "status"}, h.dir + "/fault.out");
  std::vector<std::uint8_t> junk(200, 0x5a);
  for (int i = 0; i < 200; ++i) {
    h.ops.publish("SVOC_STATUS_PLANT", junk.data(), static_cast<unsigned>(junk.size()));
    h.ops.publish("SVOC_STATUS_RT", junk.data(), static_cast<unsigned>(junk.size()));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  h.WaitPumping(fault);
  h.WaitPumping(h.rt);
  Wait(h.plant);
  const std::string fault_out = Slurp(h.dir + "/fault.out"), rt_out = Slurp(h.dir + "/rt.out");
  auto count = [](const std::string& s, const std::string& what) {
    int n = 0;
    for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count(fault_out, "decoding"), 0) << fault_out;
  EXPECT_LE(count(fault_out, "undecodable message"), 2) << fault_out;  // at most one per 10 s, per channel
  EXPECT_EQ(count(rt_out, "decoding"), 0) << rt_out;
  EXPECT_GE(h.w.rt.decode_errors, 200) << "svoc-rt counts them";
}

}  // namespace
}  // namespace svoc::test
