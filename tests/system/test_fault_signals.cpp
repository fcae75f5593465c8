// svoc-fault as a process, stopped mid-plan the ways an operator's session ends: Ctrl-C (SIGINT),
// `timeout` / systemctl stop (SIGTERM), a closed terminal or a dropped ssh (SIGHUP), Ctrl-\ (SIGQUIT).
// Each must abort the source's transient and restore nominal (abort + restore lines after the
// plan's), say so, and exit 1. Against the fake instrument on 127.0.0.1, inside scripts/netns.sh.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <string>
#include <thread>

#include "rt_app/fault/errors.hpp"
#include "tests/support/fault_test_util.hpp"
#include "tests/support/hil_test_util.hpp"

namespace svoc::fault {
namespace {

bool Has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

void StopMidPlanAndExpectRestore(int sig, const char* name) {
  SCOPED_TRACE(name);
  test::ScpiServer srv(test::kChromaIdn);
  // a -> 0.5 pu at 0.2 s, b -> 0.5 pu at 0.4 s, nominal at 3 s: one transient on the source.
  const std::string sc = test::TempFile(std::string("steps_") + name + ".toml",
                                        "name = \"steps\"\nduration_s = 3.5\n[initial]\np_total_w = 600.0\n"
                                        "[[grid]]\nt_s = 0.2\nphases = \"a\"\nresidual_pu = 0.5\n"
                                        "[[grid]]\nt_s = 0.4\nphases = \"b\"\nresidual_pu = 0.5\n"
                                        "[[grid]]\nt_s = 3.0\nphases = \"abc\"\nclear = true\n");
  const std::string log = test::TempFile(std::string("fault_") + name + ".out", "");
  svoc::test::Child c = svoc::test::Spawn({SVOC_FAULT_BIN, "--target", "scpi-tcp", "--host", "127.0.0.1", "--port", srv.sport(),
                                           "--bench", test::BenchFile(std::string("sig_") + name + ".toml"), "--arm", "run", sc},
                                          log);
  // Until the sag went out (the transient's TRIG ON; an immediate step would be VOLT:AC 25.00), then a
  // while into it.
  const char* kSagSent[] = {"TRIG ON\n", "VOLT:AC 25.00\n"};
  auto sag_sent = [&](std::string* marker) {
    for (const char* m : kSagSent) {
      if (Has(srv.all(), m)) return *marker = m, true;
    }
    return false;
  };
  std::string marker;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!sag_sent(&marker) && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_FALSE(marker.empty()) << svoc::test::Slurp(log);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(c.pid, sig);
  const int rc = svoc::test::Wait(c);
  const std::string out = svoc::test::Slurp(log);
  EXPECT_EQ(rc, kExitTarget) << out;
  EXPECT_TRUE(Has(out, std::string("interrupted by ") + name)) << out;
  EXPECT_TRUE(Has(out, "restored nominal on all phases")) << out;
  const std::string sent = srv.all();
  const std::string after = sent.substr(sent.find(marker));
  EXPECT_TRUE(Has(after, "TRIG OFF\nOUTP:MODE FIXED\n")) << "abort after the transient: " << after;
  EXPECT_TRUE(Has(after, "INST:NSEL 1\nVOLT:AC 50.00\nINST:NSEL 2\nVOLT:AC 50.00\nINST:NSEL 3\nVOLT:AC 50.00\nFREQ 50.00\n"))
      << "restore: " << after;
}

TEST(FaultSignals, SigtermMidPlanAbortsAndRestoresNominal) { StopMidPlanAndExpectRestore(SIGTERM, "SIGTERM"); }
TEST(FaultSignals, SighupMidPlanAbortsAndRestoresNominal) { StopMidPlanAndExpectRestore(SIGHUP, "SIGHUP"); }
TEST(FaultSignals, SigquitMidPlanAbortsAndRestoresNominal) { StopMidPlanAndExpectRestore(SIGQUIT, "SIGQUIT"); }
TEST(FaultSignals, SigintMidPlanAbortsAndRestoresNominal) { StopMidPlanAndExpectRestore(SIGINT, "SIGINT"); }

}  // namespace
}  // namespace svoc::fault
