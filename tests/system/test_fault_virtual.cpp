// svoc-fault's virtual target end to end (label integration, run inside scripts/netns.sh): svoc-plant
// and svoc-rt run a lock-step HIL over LCM at P* = 600 W with no grid events of their own; the paper's
// phase-a fault (scenarios/paper/fig11_fault_a_0p1.toml: a to 0.1 pu at +0.5 s, cleared at +2.0 s) is
// injected from the CLI (`svoc-fault run fig11_fault_a_0p1`). The recorded telemetry (SVOC_TELEM,
// 1 kHz) shows it: phase-a grid voltage at 0.1 pu during the fault, the healthy phases at 200 W.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <mutex>
#include <regex>
#include <thread>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "rt_app/fault/errors.hpp"
#include "tests/support/auth_test_util.hpp"
#include "tests/support/fault_test_util.hpp"

namespace svoc::fault {
namespace {

pid_t Spawn(const std::vector<std::string>& argv, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(127);
  }
  return pid;
}
int Wait(pid_t pid) {
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}
std::string Slurp(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Telemetry {
  std::mutex mu;
  std::vector<svoc_lcm::telemetry_t> v;
  void On(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::telemetry_t* m) {
    std::lock_guard<std::mutex> l(mu);
    v.push_back(*m);
  }
};

TEST(FaultVirtual, APaperPhaseAFaultReachesTheLockStepHil) {
  const std::string dir = std::filesystem::temp_directory_path().string() + "/svoc_fault_virtual_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  svoc::test::UseTestKey(dir);  // svoc-plant, svoc-rt and the in-process svoc-fault sign / verify with it
  // The HIL's own scenario: the fig11 conditions (no load, P* = 600 W) without any grid event.
  const std::string base = dir + "/base.toml";
  std::ofstream(base) << "name = \"fault_tool_base\"\nduration_s = 6.0\n[load]\nenabled = false\n[initial]\np_total_w = 600.0\n";

  lcm::LCM ops("udpm://239.255.76.67:7668?ttl=0");
  ASSERT_TRUE(ops.good());
  Telemetry tm;
  ops.subscribe("SVOC_TELEM", &Telemetry::On, &tm);
  std::atomic<bool> stop{false};
  std::thread rx([&] {
    while (!stop) ops.handleTimeout(10);
  });

  const pid_t plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", base, "--solver", "exact"}, dir + "/plant.out");
  const pid_t rt = Spawn({SVOC_RT_BIN, "-q", "-s", base, "--no-full-telemetry"}, dir + "/rt.out");
  // Let the controller synchronise and settle at 600 W before the fault.
  const auto settled = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (;;) {
    {
      std::lock_guard<std::mutex> l(tm.mu);
      if (!tm.v.empty() && tm.v.back().t_s > 0.8) break;
    }
    ASSERT_LT(std::chrono::steady_clock::now(), settled) << "HIL did not start: " << Slurp(dir + "/plant.out")
                                                         << Slurp(dir + "/rt.out");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }

  const test::CliResult r = test::Cli({"--timeout", "10s", "run", "fig11_fault_a_0p1"});
  const int rc_rt = Wait(rt);
  const int rc_plant = Wait(plant);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  stop = true;
  rx.join();
  ASSERT_EQ(r.rc, kExitOk) << r.out << r.err;
  EXPECT_EQ(rc_rt, 0) << Slurp(dir + "/rt.out");
  EXPECT_EQ(rc_plant, 0) << Slurp(dir + "/plant.out");
  EXPECT_TRUE(r.out.find("event 1/2 acknowledged") != std::string::npos) << r.out;
  EXPECT_TRUE(r.out.find("2/2 applied") != std::string::npos) << r.out;

  // Plant times of the fault and the clear, from the acknowledgements the tool printed.
  std::smatch m;
  const std::regex ack(R"(event (\d)/2 acknowledged: .* -> plant sample \d+ \(t = ([0-9.]+) s\))");
  double t_on = -1, t_off = -1;
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), ack); it != std::sregex_iterator(); ++it) {
    ((*it)[1] == "1" ? t_on : t_off) = std::stod((*it)[2]);
  }
  ASSERT_GT(t_on, 0.0) << r.out;
  EXPECT_NEAR(t_off - t_on, 1.5, 1e-3);

  // During the fault (from 100 ms after the onset, as the paper case's "fault" window).
  double va2 = 0, vb2 = 0;
  std::array<double, 3> p{};
  int n = 0;
  {
    std::lock_guard<std::mutex> l(tm.mu);
    for (const auto& s : tm.v) {
      if (s.t_s < t_on + 0.1 || s.t_s >= t_off) continue;
      va2 += s.v_grid_v[0] * s.v_grid_v[0];
      vb2 += s.v_grid_v[1] * s.v_grid_v[1];
      for (int x = 0; x < 3; ++x) p[x] += s.p_w[x];
      ++n;
    }
  }
  ASSERT_GT(n, 1000) << "telemetry samples in the fault window";
  const double va_rms = std::sqrt(va2 / n), vb_rms = std::sqrt(vb2 / n);
  std::printf("fault at plant t = %.4f s, cleared at %.4f s; %d samples: v_grid_a %.3f V rms (%.3f pu), "
              "v_grid_b %.3f V rms, P = [%.1f, %.1f, %.1f] W\n%s",
              t_on, t_off, n, va_rms, va_rms / 50.0, vb_rms, p[0] / n, p[1] / n, p[2] / n, r.out.c_str());
  EXPECT_NEAR(va_rms / 50.0, 0.1, 0.01) << "phase-a grid voltage during the fault";
  EXPECT_NEAR(vb_rms / 50.0, 1.0, 0.02) << "phase-b grid voltage during the fault";
  for (int x = 1; x < 3; ++x) EXPECT_NEAR(p[x] / n, 200.0, 10.0) << "healthy phase " << "abc"[x] << " P";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace svoc::fault
