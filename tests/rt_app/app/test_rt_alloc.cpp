// Zero heap calls on the RT thread over 10^5 cycles with telemetry on: svoc-rt's wiring (RtNode)
// in-process with the LCM front end (its I/O on an I/O thread, and inline on the RT thread), the ops bus (full-rate and decimated telemetry, status) and
// the virtual plant node in another thread, over real LCM udpm (run under scripts/netns.sh). Only
// the RT thread is counted (ThreadMallocGuard); the LCM, telemetry and plant threads allocate.
#include <gtest/gtest.h>

#include <thread>

#include "io_drivers/lcm/lcm_frontend.hpp"
#include "plant_hil/app/plant_node.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/app/rt_node.hpp"
#include "rt_app/config/controller_config.hpp"
#include "tests/support/auth_test_util.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::test {
namespace {

// inline_io: the RT thread also does the LCM socket I/O ([rt] lcm_io = "inline").
void ExpectNoHeapCallsOnTheRtThread(bool inline_io) {
  const std::string root = SVOC_SOURCE_DIR;
  const std::string path = root + "/config/svoc.toml";
  const toml::table t = config::ParseFile(path);
  config::TableReader r(t, path);
  config::TableReader c = r.Table("controller");
  config::TableReader pt = r.Table("plant");
  config::TableReader rtt = r.Table("rt");
  config::TableReader ht = r.Table("hil");
  app::RtNodeOptions o;
  o.cp = config::LoadControllerParams(c);
  const plant::PlantConfig pc = plant::LoadPlantConfig(pt);
  o.rt = app::LoadRtConfig(rtt);
  const app::HilConfig hil = app::LoadHilConfig(ht);
  const sim::Scenario sc = sim::LoadScenario(root + "/scenarios/hil/throughput_10s.toml");
  constexpr std::uint64_t kSteps = 100000;  // 5 s: sync, power step, phase-a fault and its clearing

  o.rt.telemetry_full = true;
  o.rt.cpus.clear();
  o.rt.io_cpus.clear();
  o.ops_url = hil.ops_url;
  o.scenario = &sc;
  o.stop_after_samples = kSteps;
  o.quiet = true;
  const std::string key_dir = std::filesystem::temp_directory_path().string() + "/svoc_rt_alloc_" + std::to_string(::getpid());
  std::filesystem::create_directories(key_dir);
  o.auth.key = UseTestKey(key_dir);  // setpoints are verified on the service thread, never on the RT thread
  ThreadMallocGuard::Reset();
  o.on_rt_start = [] { ThreadMallocGuard::ArmThisThread(); };
  o.on_rt_end = [] { ThreadMallocGuard::DisarmThisThread(); };

  io::LcmFrontEndOptions lo;
  lo.url = hil.control_url;
  lo.inline_io = inline_io;
  io::LcmFrontEnd fe(lo);
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  app::RtNode node(o, fe);
  ASSERT_TRUE(node.Start(&err)) << err;

  plant_app::PlantNodeOptions po;
  po.control_url = hil.control_url;
  po.solver = plant::PlantSolverKind::kExact;
  po.steps = kSteps;
  po.quiet = true;
  po.auth.key = o.auth.key;
  plant_app::PlantSummary ps;
  std::thread plant([&] { ps = plant_app::RunPlantNode(sc, pc.params, po); });
  const int rc = node.Run();
  plant.join();
  fe.Close();
  ASSERT_EQ(rc, 0);
  ASSERT_TRUE(ps.ok) << ps.error;
  EXPECT_EQ(node.summary().samples, kSteps);
  EXPECT_GE(node.runner().stats().cycles.load(), kSteps);
  EXPECT_EQ(node.summary().telemetry_dropped, 0u);
  EXPECT_EQ(ThreadMallocGuard::Count(), 0u) << "heap calls on the RT thread";
  std::filesystem::remove_all(key_dir);
}

TEST(RtThreadAllocation, NoHeapCallsOnTheRtThreadOver1e5CyclesWithTelemetryOn) { ExpectNoHeapCallsOnTheRtThread(false); }

TEST(RtThreadAllocation, NoHeapCallsOnTheRtThreadWhenItDoesTheLcmSocketIoItself) {
  ExpectNoHeapCallsOnTheRtThread(true);
}

}  // namespace
}  // namespace svoc::test
