// Two-process HIL over real LCM udpm (run inside scripts/netns.sh: private network namespace,
// multicast on lo only). svoc-plant and svoc-rt run a paper scenario in lock-step while lcm-logger
// records the full-rate telemetry; the recorded time series must equal the in-process simulator's
// (svoc-sim's RunScenario, same controller, same ARKODE plant) BIT FOR BIT: lock-step makes the
// exchange deterministic (one step per measurement, events applied by sample), LCM carries doubles
// as their 64-bit patterns, and both sides run the same compiled plant and controller code.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/setpoint_ack_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "config/controller_config.hpp"
#include "hil_test_util.hpp"
#include "model/plant_config.hpp"
#include "sim/metrics.hpp"
#include "sim/runner.hpp"
#include "sim/scenario_player.hpp"

namespace svoc::test {
namespace {

const std::string kRoot = SVOC_SOURCE_DIR;
const std::string kOps = "udpm://239.255.76.67:7668?ttl=0";
const std::string kControl = "udpm://239.255.76.67:7667?ttl=0";

struct Params {
  control::ControllerParams cp;
  plant::PlantConfig pc;
};
Params Load() {
  Params p;
  const std::string path = kRoot + "/config/svoc.toml";
  const toml::table root = config::ParseFile(path);
  config::TableReader r(root, path);
  config::TableReader c = r.Table("controller");
  p.cp = config::LoadControllerParams(c);
  config::TableReader pt = r.Table("plant");
  p.pc = plant::LoadPlantConfig(pt);
  return p;
}

std::string TmpDir(const std::string& name) {
  const std::string d = std::filesystem::temp_directory_path().string() + "/svoc_hil_" + name + "_" +
                        std::to_string(getpid());
  std::filesystem::create_directories(d);
  return d;
}

struct HilRun {
  int rc_plant = -1, rc_rt = -1;
  std::string plant_out, rt_out;
  std::vector<svoc_lcm::telemetry_t> telem;         // svoc-rt's own log (lossless)
  std::vector<svoc_lcm::telemetry_t> logger_telem;  // lcm-logger's recording over udpm
};
std::vector<svoc_lcm::telemetry_t> ReadTelemetry(const std::string& log) {
  std::vector<svoc_lcm::telemetry_t> v;
  for (const auto& raw : ReadLog(log, "SVOC_TELEM_FULL")) {
    auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
    if (b->decode(raw.data(), 0, static_cast<int>(raw.size())) < 0) continue;
    for (int i = 0; i < b->count; ++i) v.push_back(b->samples[i]);
  }
  return v;
}

HilRun RunTwoProcesses(const std::string& scenario, const std::string& dir, const std::string& solver) {
  HilRun h;
  const std::string log = dir + "/telemetry.lcmlog";
  Child logger = Spawn({SVOC_LCM_LOGGER, "-f", "-c", "SVOC_TELEM_FULL", "--lcm-url=" + kOps + "&recv_buf_size=16777216", log},
                       dir + "/logger.out");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // logger subscribed
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", scenario, "--solver", solver}, dir + "/plant.out");
  Child rt = Spawn({SVOC_RT_BIN, "-q", "-s", scenario, "--log", dir + "/rt.lcmlog"}, dir + "/rt.out");
  h.rc_rt = Wait(rt);
  h.rc_plant = Wait(plant);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // logger drains
  kill(logger.pid, SIGINT);
  Wait(logger);
  h.plant_out = Slurp(plant.log);
  h.rt_out = Slurp(rt.log);
  h.telem = ReadTelemetry(dir + "/rt.lcmlog");
  h.logger_telem = ReadTelemetry(log);
  return h;
}

TEST(HilLcm, LockStepRunOfAPaperScenarioEqualsTheInProcessSimulatorBitForBit) {
  const std::string path = kRoot + "/scenarios/paper/fig11_fault_a_0p1.toml";
  const Params p = Load();
  const sim::Scenario sc = sim::LoadScenario(path);
  const std::string dir = TmpDir("fig11");
  const HilRun h = RunTwoProcesses(path, dir, "arkode");
  ASSERT_EQ(h.rc_rt, 0) << h.rt_out;
  ASSERT_EQ(h.rc_plant, 0) << h.plant_out;

  // The log holds every sample exactly once, in order: the sequence counters prove nothing was lost.
  const auto n = static_cast<std::size_t>(std::llround(sc.duration_s / p.cp.ts_s));
  std::int64_t gaps = 0, first_gap = -1;
  for (std::size_t k = 1; k < h.telem.size(); ++k) {
    if (h.telem[k].seq != h.telem[k - 1].seq + 1) {
      ++gaps;
      if (first_gap < 0) first_gap = h.telem[k - 1].seq;
    }
  }
  ASSERT_EQ(h.telem.size(), n) << h.rt_out << "first seq " << (h.telem.empty() ? -1 : h.telem.front().seq)
                               << " last seq " << (h.telem.empty() ? -1 : h.telem.back().seq) << " gaps " << gaps
                               << " first gap after " << first_gap;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(h.telem[k].seq, static_cast<std::int64_t>(k));
    ASSERT_EQ(h.telem[k].sample, static_cast<std::int64_t>(k));
    ASSERT_EQ(h.telem[k].dropped, 0);
  }

  // lcm-logger's recording over udpm: what it holds is the same bit for bit; the sequence counters
  // show whether it lost any (a logger starved of CPU for > ~100 ms loses batches; reported, not
  // asserted, since it depends on the machine's load).
  std::size_t logger_mismatch = 0;
  for (const auto& t : h.logger_telem) {
    const auto& o = h.telem[static_cast<std::size_t>(t.seq)];
    logger_mismatch += std::memcmp(t.v_pcc_v, o.v_pcc_v, sizeof(t.v_pcc_v)) != 0 || t.sample != o.sample;
  }
  EXPECT_EQ(logger_mismatch, 0u);
  EXPECT_GT(h.logger_telem.size(), n / 2);
  std::printf("lcm-logger recorded %zu of %zu samples (%zu lost, detected by seq gaps)\n", h.logger_telem.size(), n,
              n - h.logger_telem.size());

  // Reference 1: svoc-sim's runner (one-cycle P, Q, I series and the metrics).
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kArkode;
  opt.keep_trace = true;
  const sim::RunResult ref = sim::RunScenario(sc, p.cp, p.pc.params, opt);
  ASSERT_TRUE(ref.ok);
  sim::MetricsAccumulator acc(sc, p.cp.ts_s, p.cp.f_n_hz);
  for (const auto& t : h.telem) {
    acc.Add(static_cast<double>(t.sample) * p.cp.ts_s, {t.v_pcc_v[0], t.v_pcc_v[1], t.v_pcc_v[2]},
            {t.i_inv_a[0], t.i_inv_a[1], t.i_inv_a[2]}, t.freq_hz, {t.p_target_w[0], t.p_target_w[1], t.p_target_w[2]});
  }
  ASSERT_EQ(acc.p_w().size(), ref.trace.p_w.size());
  std::size_t diff = 0;
  for (std::size_t k = 0; k < n; ++k) {
    diff += acc.p_w()[k] != ref.trace.p_w[k] || acc.q_var()[k] != ref.trace.q_var[k] ||
            acc.i_rms_a()[k] != ref.trace.i_rms_a[k];
  }
  EXPECT_EQ(diff, 0u) << "samples whose one-cycle P/Q/I differ from svoc-sim";
  const sim::RunMetrics hm = acc.Finish();
  ASSERT_EQ(hm.windows.size(), ref.metrics.windows.size());
  for (std::size_t w = 0; w < hm.windows.size(); ++w) {
    EXPECT_EQ(hm.windows[w].p_mean_w, ref.metrics.windows[w].p_mean_w) << hm.windows[w].name;
    EXPECT_EQ(hm.windows[w].i_rms_max_a, ref.metrics.windows[w].i_rms_max_a) << hm.windows[w].name;
  }
  EXPECT_EQ(hm.i_inst_max_a, ref.metrics.i_inst_max_a);

  // Reference 2: the raw signals of the same wiring in one process (measurement in, reference out).
  sim::ScenarioPlant plant(sc, p.pc.params, plant::PlantSolverKind::kArkode);
  sim::SetpointPlayer sp(sc);
  auto ctrl = control::MakeController(control::ControllerKind::kSvoc, p.cp);
  ASSERT_TRUE(ctrl->SetSetpoint(sc.initial).ok());
  control::ControllerInputs in;
  control::ControllerOutputs out;
  std::size_t raw_diff = 0, first = n;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * p.cp.ts_s;
    sp.Apply(t, *ctrl, nullptr);
    const plant::PlantMeasurements m = plant.Measure();
    in = {k, t, m.v_pcc_v, m.i_inv_a, m.v_grid_v, m.v_dc_v};
    ctrl->Step(in, &out);
    plant.Step({out.v_inv_ref_v, out.gates_enabled});
    const auto& tm = h.telem[k];
    bool d = tm.gates_enabled != out.gates_enabled || tm.freq_hz != ctrl->telemetry().freq_hz;
    for (int x = 0; x < 3; ++x) {
      d |= std::memcmp(&tm.v_pcc_v[x], &m.v_pcc_v[x], 8) != 0 || std::memcmp(&tm.i_inv_a[x], &m.i_inv_a[x], 8) != 0 ||
           std::memcmp(&tm.v_grid_v[x], &m.v_grid_v[x], 8) != 0 ||
           std::memcmp(&tm.v_inv_ref_v[x], &out.v_inv_ref_v[x], 8) != 0;
    }
    if (d && first == n) first = k;
    raw_diff += d;
  }
  EXPECT_EQ(raw_diff, 0u) << "first differing sample " << first;
  std::filesystem::remove_all(dir);
}

// Run-time commands over LCM while the loop runs: a NaN setpoint and an over-rating one are rejected
// (acked as rejected, counted in status, never applied); a valid one is applied; a grid event is
// acknowledged with the sample it applies at.
TEST(HilLcm, RuntimeSetpointsAreValidatedAndGridEventsAcknowledged) {
  const std::string path = kRoot + "/scenarios/paper/fig09_power_step.toml";
  const std::string dir = TmpDir("cmds");
  lcm::LCM ops(kOps), ctl(kControl);
  ASSERT_TRUE(ops.good() && ctl.good());
  struct Rx {
    std::vector<svoc_lcm::setpoint_ack_t> acks;
    std::vector<svoc_lcm::grid_event_ack_t> gacks;
    svoc_lcm::status_t last_rt{};
    bool have_rt = false;
    std::vector<svoc_lcm::telemetry_t> telem;
    void Ack(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::setpoint_ack_t* m) { acks.push_back(*m); }
    void GAck(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::grid_event_ack_t* m) { gacks.push_back(*m); }
    void St(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* m) {
      last_rt = *m;
      have_rt = true;
    }
    void Tm(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::telemetry_t* m) { telem.push_back(*m); }
  } rx;
  ops.subscribe("SVOC_SETPOINT_ACK", &Rx::Ack, &rx);
  ops.subscribe("SVOC_STATUS_RT", &Rx::St, &rx);
  ops.subscribe("SVOC_TELEM", &Rx::Tm, &rx);
  ctl.subscribe("SVOC_GRID_EVENT_ACK", &Rx::GAck, &rx);

  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", path, "--solver", "exact"}, dir + "/plant.out");
  Child rt = Spawn({SVOC_RT_BIN, "-q", "-s", path, "--no-full-telemetry"}, dir + "/rt.out");
  auto pump = [&](int ms) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < until) {
      ops.handleTimeout(5);
      ctl.handleTimeout(0);
    }
  };
  pump(300);
  svoc_lcm::setpoint_t sp{};
  sp.seq = 1;
  sp.p_w[0] = sp.p_w[1] = sp.p_w[2] = 100.0;
  sp.p_w[1] = std::nan("");
  ops.publish("SVOC_SETPOINT", &sp);
  sp = {};
  sp.seq = 2;
  sp.p_w[0] = sp.p_w[1] = sp.p_w[2] = 1000.0;  // 1 kVA per phase > 333 VA
  ops.publish("SVOC_SETPOINT", &sp);
  sp = {};
  sp.seq = 3;
  sp.p_w[0] = sp.p_w[1] = sp.p_w[2] = 50.0;
  sp.q_var[0] = sp.q_var[1] = sp.q_var[2] = 10.0;
  ops.publish("SVOC_SETPOINT", &sp);
  svoc_lcm::grid_event_t ge{};
  ge.seq = 7;
  ge.at_sample = -1;
  ge.phases[1] = 1;
  ge.has_residual = 1;
  ge.residual_pu = 0.9;
  ctl.publish("SVOC_GRID_EVENT", &ge);
  ge.seq = 8;
  ge.residual_pu = std::nan("");  // rejected
  ctl.publish("SVOC_GRID_EVENT", &ge);
  // Keep receiving while the run goes on (a blocked test would overflow its socket buffer).
  int rc_rt = -1, rc_plant = -1;
  while (rc_rt < 0 || rc_plant < 0) {
    pump(50);
    int st = 0;
    if (rc_rt < 0 && waitpid(rt.pid, &st, WNOHANG) == rt.pid) rc_rt = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    if (rc_plant < 0 && waitpid(plant.pid, &st, WNOHANG) == plant.pid) rc_plant = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  }
  pump(300);
  EXPECT_EQ(rc_rt, 0) << Slurp(dir + "/rt.out");
  EXPECT_EQ(rc_plant, 0) << Slurp(dir + "/plant.out");

  ASSERT_EQ(rx.acks.size(), 3u);
  std::sort(rx.acks.begin(), rx.acks.end(), [](auto& a, auto& b) { return a.seq < b.seq; });
  EXPECT_FALSE(rx.acks[0].accepted);
  EXPECT_EQ(rx.acks[0].error, 1);  // not finite
  EXPECT_EQ(rx.acks[0].phase, 1);
  EXPECT_FALSE(rx.acks[1].accepted);
  EXPECT_EQ(rx.acks[1].error, 2);  // over rating
  EXPECT_TRUE(rx.acks[2].accepted);
  ASSERT_TRUE(rx.have_rt);
  EXPECT_EQ(rx.last_rt.setpoints_rejected, 2);
  EXPECT_EQ(rx.last_rt.setpoints_accepted, 1);
  EXPECT_EQ(rx.last_rt.state, 3);  // finished
  EXPECT_GT(rx.last_rt.rss_kb, 0);
  // The rejected setpoints never reached the target: after the accepted one it is 50 W per phase,
  // and it was never NaN or 1000 W.
  ASSERT_FALSE(rx.telem.empty());
  for (const auto& t : rx.telem) {
    for (int x = 0; x < 3; ++x) {
      EXPECT_TRUE(std::isfinite(t.p_target_w[x]));
      EXPECT_LT(t.p_target_w[x], 400.0);
    }
  }
  ASSERT_EQ(rx.gacks.size(), 2u);
  std::sort(rx.gacks.begin(), rx.gacks.end(), [](auto& a, auto& b) { return a.seq < b.seq; });
  EXPECT_TRUE(rx.gacks[0].accepted);
  EXPECT_GT(rx.gacks[0].sample, 0);
  EXPECT_FALSE(rx.gacks[1].accepted) << "seq " << rx.gacks[1].seq << " residual " << ge.residual_pu << " sample " << rx.gacks[1].sample;
  EXPECT_EQ(rx.gacks[1].error, 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace svoc::test
