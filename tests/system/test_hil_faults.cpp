// Process-level fault tests of the two-process HIL over real LCM udpm (run under scripts/netns.sh):
// svoc-plant is SIGKILLed mid-run; svoc-rt must detect it with its measurement watchdog
// ([rt] lockstep_meas_timeout_ms), latch the safe state and say why in its status; a restarted
// plant is a new measurement stream that stays in the safe state (gates off) until the operator
// resets with `svoc-fault reset`; then the controller synchronises and delivers its setpoint again.
// The figures (detection time, samples) are printed and recorded as test properties.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <atomic>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/reset_ack_t.hpp>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "tests/support/auth_test_util.hpp"
#include "tests/support/hil_test_util.hpp"

namespace svoc::test {
namespace {

const std::string kOps = "udpm://239.255.76.67:7668?ttl=0";
using Clock = std::chrono::steady_clock;

// The test's folder, with its own key as $SVOC_KEY_FILE: svoc-rt / svoc-plant verify, svoc-fault
// signs (docs/HIL.md "Security").
std::string KeyedTmpDir(const std::string& tag) {
  const std::string d = TmpDir("faults_" + tag);
  UseTestKey(d);
  return d;
}

struct Rx {
  svoc_lcm::status_t rt{};
  int rt_count = 0;
  svoc_lcm::telemetry_t tm{};
  int tm_count = 0;
  void St(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* m) {
    rt = *m;
    ++rt_count;
  }
  void Tm(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::telemetry_t* m) {
    tm = *m;
    ++tm_count;
  }
};

// Runs `svoc-fault reset`; returns its exit code, output in *out.
int FaultReset(const std::string& dir, std::string* out) {
  const std::string log = dir + "/reset.out";
  Child c = Spawn({SVOC_FAULT_BIN, "reset"}, log);
  const int rc = Wait(c);
  *out = Slurp(log);
  return rc;
}

TEST(HilFaults, PlantKilledMidRunTripsTheControllerAndAResetResumesOnTheRestartedPlant) {
  const std::string dir = KeyedTmpDir("kill");
  const std::string scen = dir + "/steady.toml";
  {
    std::ofstream f(scen);
    f << "name = \"steady\"\ndescription = \"600 W, nominal grid\"\nduration_s = 60.0\n"
         "[load]\nenabled = false\n[initial]\np_total_w = 600.0\n";
  }
  lcm::LCM ops(kOps);
  ASSERT_TRUE(ops.good());
  Rx rx;
  ops.subscribe("SVOC_STATUS_RT", &Rx::St, &rx);
  ops.subscribe("SVOC_TELEM", &Rx::Tm, &rx);
  auto pump_until = [&](double timeout_s, auto&& done) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
      ops.handleTimeout(5);
      if (done()) return true;
    }
    return false;
  };

  Child rt = Spawn({SVOC_RT_BIN, "-s", scen, "--no-full-telemetry"}, dir + "/rt.out");
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", scen, "--solver", "exact"}, dir + "/plant_a.out");
  // Running with the gates on and the power delivered (0.5 s of plant time).
  ASSERT_TRUE(pump_until(30.0, [&] { return rx.tm_count && rx.tm.mode == 1 && rx.tm.gates_enabled && rx.tm.t_s > 0.5; }))
      << Slurp(dir + "/rt.out");
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(rx.tm.p_w[x], 200.0, 20.0);
  std::string out;
  EXPECT_EQ(FaultReset(dir, &out), 1) << out;  // nothing to reset yet: refused, changes nothing
  EXPECT_NE(out.find("nothing was tripped"), std::string::npos) << out;

  // ---- kill the plant ----
  const auto t_kill = Clock::now();
  kill(plant.pid, SIGKILL);
  EXPECT_EQ(Wait(plant), 128 + SIGKILL);
  ASSERT_TRUE(pump_until(8.0, [&] { return rx.rt.trip_cause == 7; })) << Slurp(dir + "/rt.out");
  const double seen_s = std::chrono::duration<double>(Clock::now() - t_kill).count();
  const double detect_ms = rx.rt.trip_value;  // silence when the watchdog fired
  EXPECT_EQ(rx.rt.state, 2);                 // safe
  EXPECT_EQ(rx.rt.meas_timeouts, 1);
  EXPECT_GE(detect_ms, 2000.0);                   // [rt] lockstep_meas_timeout_ms
  EXPECT_LT(detect_ms, 2000.0 + 100.0 + 400.0);   // + one lockstep_timeout_ms wait + scheduling slack
  std::printf("plant killed: watchdog fired after %.1f ms of silence; status showed the trip %.3f s after the kill\n",
              detect_ms, seen_s);
  RecordProperty("detect_ms", std::to_string(detect_ms));
  RecordProperty("status_after_kill_s", std::to_string(seen_s));
  // A reset while there are no measurements is refused (it would only trip again).
  EXPECT_EQ(FaultReset(dir, &out), 1) << out;
  EXPECT_NE(out.find("no measurements"), std::string::npos) << out;
  EXPECT_EQ(rx.rt.resets, 0);

  // ---- restart the plant: a new stream, still safe ----
  Child plant_b = Spawn({SVOC_PLANT_BIN, "-q", "-s", scen, "--solver", "exact"}, dir + "/plant_b.out");
  const int tm0 = rx.tm_count;
  ASSERT_TRUE(pump_until(10.0, [&] { return rx.rt.sessions == 2 && rx.tm_count > tm0 + 200; })) << Slurp(dir + "/rt.out");
  EXPECT_EQ(rx.rt.trip_cause, 7);  // latched
  EXPECT_EQ(rx.rt.state, 2);
  EXPECT_FALSE(rx.tm.gates_enabled);
  EXPECT_EQ(rx.tm.mode, 2);
  EXPECT_LT(rx.tm.t_s, 30.0);  // the new plant's time, restarted near 0

  // ---- operator reset: synchronise, run, deliver the setpoint again ----
  EXPECT_EQ(FaultReset(dir, &out), 0) << out;
  EXPECT_NE(out.find("cleared the measurement timeout trip"), std::string::npos) << out;
  ASSERT_TRUE(pump_until(5.0, [&] { return rx.rt.trip_cause == 0 && rx.rt.resets == 1; })) << Slurp(dir + "/rt.out");
  double t_on = -1.0;
  ASSERT_TRUE(pump_until(10.0, [&] {
    if (t_on < 0 && rx.tm.gates_enabled && rx.tm.mode == 1) t_on = rx.tm.t_s;
    return t_on >= 0 && rx.tm.t_s > t_on + 1.0;
  })) << Slurp(dir + "/rt.out");
  EXPECT_EQ(rx.rt.state, 1);
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(rx.tm.p_w[x], 200.0, 20.0) << "phase " << x;  // +-10 %: settled (Fig. 9: +-2 % in 105 ms)

  kill(rt.pid, SIGTERM);
  const int rc_rt = Wait(rt);
  EXPECT_LT(rc_rt, 128) << "svoc-rt must exit, not die, on SIGTERM";
  kill(plant_b.pid, SIGKILL);
  Wait(plant_b);
  const std::string rt_out = Slurp(dir + "/rt.out");
  EXPECT_NE(rt_out.find("TRIPPED: measurement timeout trip"), std::string::npos) << rt_out;
  EXPECT_NE(rt_out.find("sessions=2 resets=1"), std::string::npos) << rt_out;
  std::filesystem::remove_all(dir);
}

// Parses "key=<integer>" out of svoc-rt's summary lines; -1 if absent.
long long SummaryField(const std::string& out, const std::string& key) {
  const std::string k = " " + key + "=";
  const auto p = out.rfind(k);
  if (p == std::string::npos) return -1;
  return std::stoll(out.substr(p + k.size()));
}

// svoc-rt --log on a full disk (/dev/full: every write fails with ENOSPC) and on a slow one (a FIFO
// read at ~200 kB/s, far below the ~15 MB/s of full-rate telemetry): the HIL run itself is
// untouched (every sample stepped, no telemetry dropped, no overrun), the log loss is counted and
// reported on stderr.
void RunWithLog(const std::string& dir, const std::string& log_path, std::string* rt_out, int log_queue_batches = 0) {
  const std::string path = std::string(SVOC_SOURCE_DIR) + "/scenarios/paper/fig09_power_step.toml";
  std::string config = std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml";
  if (log_queue_batches > 0) {  // the shipped table with a smaller log ring (the run is short)
    std::string text = Slurp(config);
    const auto p = text.find("log_queue_batches = ");
    EXPECT_NE(p, std::string::npos);
    text.replace(p, text.find(' ', p + 20) - p, "log_queue_batches = " + std::to_string(log_queue_batches));
    config = dir + "/svoc.toml";
    std::ofstream(config) << text;
  }
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-c", config, "-s", path, "--solver", "exact"}, dir + "/plant.out");
  Child rt = Spawn({SVOC_RT_BIN, "-q", "-c", config, "-s", path, "--log", log_path}, dir + "/rt.out");
  EXPECT_EQ(Wait(rt), 0) << Slurp(dir + "/rt.out");
  EXPECT_EQ(Wait(plant), 0) << Slurp(dir + "/plant.out");
  *rt_out = Slurp(dir + "/rt.out");
  EXPECT_EQ(SummaryField(*rt_out, "samples"), 40000) << *rt_out;  // fig09: 2 s at 20 kHz, all stepped
  EXPECT_EQ(SummaryField(*rt_out, "telemetry_dropped"), 0) << *rt_out;
  EXPECT_EQ(SummaryField(*rt_out, "overruns"), 0) << *rt_out;
}

TEST(HilFaults, AFullLogDiskLosesOnlyTheLogCountedAndReported) {
  const std::string dir = KeyedTmpDir("full");
  std::string out;
  RunWithLog(dir, "/dev/full", &out);
  EXPECT_EQ(SummaryField(out, "log_written"), 0) << out;
  // 2 s of telemetry = 2000 batches + ~20 status events, every one lost and counted.
  EXPECT_GE(SummaryField(out, "log_dropped"), 2000) << out;
  EXPECT_GE(SummaryField(out, "log_errors"), 1) << out;
  EXPECT_NE(out.find("WARNING: the log lost"), std::string::npos) << out;
  std::filesystem::remove_all(dir);
}

TEST(HilFaults, ASlowLogDiskLosesOnlyTheLogCountedAndReported) {
  const std::string dir = KeyedTmpDir("slow");
  const std::string fifo = dir + "/log.fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::atomic<long long> read_bytes{0};
  std::thread reader([&] {
    const int fd = ::open(fifo.c_str(), O_RDONLY);
    char buf[4096];
    while (fd >= 0) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n <= 0) break;
      read_bytes += n;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (fd >= 0) ::close(fd);
  });
  std::string out;
  RunWithLog(dir, fifo, &out, 256);  // 0.25 s of telemetry: a 2 s run overflows it
  reader.join();
  const long long written = SummaryField(out, "log_written"), dropped = SummaryField(out, "log_dropped");
  EXPECT_GT(written, 0) << out;
  EXPECT_GT(SummaryField(out, "log_dropped_full"), 0) << out;  // the ring filled: the disk was too slow
  EXPECT_GE(written + dropped, 2000) << out;
  EXPECT_NE(out.find("WARNING: the log lost"), std::string::npos) << out;
  std::printf("slow log disk: %lld events written, %lld dropped (counted); %lld bytes read by the slow reader\n",
              written, dropped, read_bytes.load());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace svoc::test
