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
#include <fstream>
#include <thread>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/reset_ack_t.hpp>
#include <svoc_lcm/reset_t.hpp>
#include <svoc_lcm/setpoint_ack_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "plant_hil/model/plant_config.hpp"
#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/sim/metrics.hpp"
#include "rt_app/sim/runner.hpp"
#include "rt_app/sim/setpoint_player.hpp"
#include "tests/support/auth_test_util.hpp"
#include "tests/support/hil_test_util.hpp"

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
  UseTestKey(dir);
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
  ASSERT_TRUE(ref.completed);
  sim::MetricsAccumulator acc(sc, p.cp.ts_s, p.cp.f_n_hz, p.cp.v_n_rms);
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
// acknowledged with the sample it applies at. All of them signed with the run's key.
TEST(HilLcm, RuntimeSetpointsAreValidatedAndGridEventsAcknowledged) {
  const std::string path = kRoot + "/scenarios/paper/fig09_power_step.toml";
  const std::string dir = TmpDir("cmds");
  security::Signer signer(UseTestKey(dir));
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
  signer.Sign("SVOC_SETPOINT", &sp);
  ops.publish("SVOC_SETPOINT", &sp);
  sp = {};
  sp.seq = 2;
  sp.p_w[0] = sp.p_w[1] = sp.p_w[2] = 1000.0;  // 1 kVA per phase > 333 VA
  signer.Sign("SVOC_SETPOINT", &sp);
  ops.publish("SVOC_SETPOINT", &sp);
  sp = {};
  sp.seq = 3;
  sp.p_w[0] = sp.p_w[1] = sp.p_w[2] = 50.0;
  sp.q_var[0] = sp.q_var[1] = sp.q_var[2] = 10.0;
  signer.Sign("SVOC_SETPOINT", &sp);
  ops.publish("SVOC_SETPOINT", &sp);
  svoc_lcm::grid_event_t ge{};
  ge.seq = 7;
  ge.at_sample = -1;
  ge.phases[1] = 1;
  ge.has_residual = 1;
  ge.residual_pu = 0.9;
  signer.Sign("SVOC_GRID_EVENT", &ge);
  ctl.publish("SVOC_GRID_EVENT", &ge);
  ge.seq = 8;
  ge.residual_pu = std::nan("");  // rejected
  signer.Sign("SVOC_GRID_EVENT", &ge);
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


// Command authentication end to end (docs/HIL.md "Security"), real svoc-rt + svoc-plant + svoc-fault:
// forged (unsigned, plain LCM) setpoint and grid event, a replay of svoc-fault's captured signed
// messages, tampered copies of them, a stale signed one and a setpoint moved to SVOC_GRID_EVENT are
// all rejected, acked with the reason, counted in status_t and change nothing (controller P target,
// plant grid voltage); the legitimate svoc-fault setpoint and sag are applied.
TEST(HilLcm, ForgedReplayedAndTamperedCommandsAreRejectedCountedAndChangeNothing) {
  const std::string dir = TmpDir("auth");
  const auto key = UseTestKey(dir);  // $SVOC_KEY_FILE for the three processes
  security::Signer test_signer(key);
  const std::string base = dir + "/base.toml";  // 100 W per phase, no events of its own
  std::ofstream(base) << "name = \"auth_base\"\nduration_s = 8.0\n[load]\nenabled = false\n[initial]\np_total_w = 300.0\n";

  lcm::LCM ops(kOps), ctl(kControl);
  ASSERT_TRUE(ops.good() && ctl.good());
  struct Rx {
    std::vector<svoc_lcm::setpoint_ack_t> acks;
    std::vector<svoc_lcm::grid_event_ack_t> gacks;
    std::vector<svoc_lcm::reset_ack_t> racks;
    svoc_lcm::status_t rt{}, plant{};
    bool have_rt = false, have_plant = false;
    std::vector<svoc_lcm::telemetry_t> telem;
    std::vector<std::vector<std::uint8_t>> sp_wire, ge_wire;  // what went over the bus (svoc-fault's signed ones)
    void Ack(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::setpoint_ack_t* m) { acks.push_back(*m); }
    void GAck(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::grid_event_ack_t* m) { gacks.push_back(*m); }
    void RAck(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::reset_ack_t* m) { racks.push_back(*m); }
    void StRt(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* m) {
      rt = *m;
      have_rt = true;
    }
    void StPlant(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::status_t* m) {
      plant = *m;
      have_plant = true;
    }
    void Tm(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::telemetry_t* m) { telem.push_back(*m); }
    void SpRaw(const lcm::ReceiveBuffer* rb, const std::string&) {
      const auto* d = static_cast<const std::uint8_t*>(rb->data);
      sp_wire.emplace_back(d, d + rb->data_size);
    }
    void GeRaw(const lcm::ReceiveBuffer* rb, const std::string&) {
      const auto* d = static_cast<const std::uint8_t*>(rb->data);
      ge_wire.emplace_back(d, d + rb->data_size);
    }
  } rx;
  ops.subscribe("SVOC_SETPOINT_ACK", &Rx::Ack, &rx);
  ops.subscribe("SVOC_STATUS_RT", &Rx::StRt, &rx);
  ops.subscribe("SVOC_STATUS_PLANT", &Rx::StPlant, &rx);
  ops.subscribe("SVOC_TELEM", &Rx::Tm, &rx);
  ops.subscribe("SVOC_SETPOINT", &Rx::SpRaw, &rx);
  ops.subscribe("SVOC_RESET_ACK", &Rx::RAck, &rx);
  ctl.subscribe("SVOC_GRID_EVENT_ACK", &Rx::GAck, &rx);
  ctl.subscribe("SVOC_GRID_EVENT", &Rx::GeRaw, &rx);

  Child plant = Spawn({SVOC_PLANT_BIN, "-s", base, "--solver", "exact"}, dir + "/plant.out");
  Child rt = Spawn({SVOC_RT_BIN, "-s", base, "--no-full-telemetry"}, dir + "/rt.out");
  auto pump = [&](int ms) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < until) {
      ops.handleTimeout(2);
      ctl.handleTimeout(0);
    }
  };
  // Waits for the next setpoint / grid-event ack (up to 5 s) and returns it.
  auto next_ack = [&](std::size_t n_before) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (rx.acks.size() <= n_before && std::chrono::steady_clock::now() < until) pump(5);
    return rx.acks.size() > n_before ? rx.acks[n_before] : svoc_lcm::setpoint_ack_t{};
  };
  auto next_gack = [&](std::size_t n_before) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (rx.gacks.size() <= n_before && std::chrono::steady_clock::now() < until) pump(5);
    svoc_lcm::grid_event_ack_t none{};
    none.error = -1;
    return rx.gacks.size() > n_before ? rx.gacks[n_before] : none;
  };
  // svoc-fault as a child while this process keeps receiving.
  auto fault = [&](const std::vector<std::string>& args, const std::string& name) {
    std::vector<std::string> argv = {SVOC_FAULT_BIN};
    argv.insert(argv.end(), args.begin(), args.end());
    Child c = Spawn(argv, dir + "/" + name + ".out");
    int st = 0;
    while (waitpid(c.pid, &st, WNOHANG) != c.pid) pump(10);
    return std::make_pair(WIFEXITED(st) ? WEXITSTATUS(st) : 128, Slurp(c.log));
  };
  const auto start = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!(rx.have_rt && rx.have_plant && !rx.telem.empty() && rx.telem.back().t_s > 0.3)) {
    ASSERT_LT(std::chrono::steady_clock::now(), start) << Slurp(dir + "/plant.out") << Slurp(dir + "/rt.out");
    pump(10);
  }

  // 1. Forged: plain LCM, no MAC. 300 W per phase would be a change; phase a to 0.1 pu a fault.
  svoc_lcm::setpoint_t forged{};
  forged.seq = 101;
  forged.p_w[0] = forged.p_w[1] = forged.p_w[2] = 300.0;
  forged.auth_counter = security::UtimeNow();
  ops.publish("SVOC_SETPOINT", &forged);
  const auto a_forged = next_ack(rx.acks.size());
  EXPECT_EQ(a_forged.seq, 101);
  EXPECT_FALSE(a_forged.accepted);
  EXPECT_EQ(a_forged.error, 4) << "unauthenticated";
  svoc_lcm::grid_event_t forged_ge{};
  forged_ge.seq = 201;
  forged_ge.at_sample = -1;
  forged_ge.phases[0] = 1;
  forged_ge.has_residual = 1;
  forged_ge.residual_pu = 0.1;
  ctl.publish("SVOC_GRID_EVENT", &forged_ge);
  const auto g_forged = next_gack(rx.gacks.size());
  EXPECT_EQ(g_forged.seq, 201);
  EXPECT_FALSE(g_forged.accepted);
  EXPECT_EQ(g_forged.error, 4) << "unauthenticated";

  // 2. The legitimate commands, from svoc-fault (signed with $SVOC_KEY_FILE): 150 W total, phase b to 0.8 pu.
  const std::size_t n_sp_wire = rx.sp_wire.size(), n_ge_wire = rx.ge_wire.size();
  auto [rc_sp, out_sp] = fault({"--timeout", "5s", "setpoint", "--p", "150W"}, "fault_sp");
  ASSERT_EQ(rc_sp, 0) << out_sp;
  auto [rc_sag, out_sag] = fault({"--timeout", "5s", "--no-follow", "sag", "b", "0.8pu"}, "fault_sag");
  ASSERT_EQ(rc_sag, 0) << out_sag;
  pump(100);
  ASSERT_EQ(rx.sp_wire.size(), n_sp_wire + 1) << "svoc-fault's setpoint captured";
  ASSERT_EQ(rx.ge_wire.size(), n_ge_wire + 1) << "svoc-fault's grid event captured";
  const std::vector<std::uint8_t> sp_signed = rx.sp_wire.back(), ge_signed = rx.ge_wire.back();
  svoc_lcm::setpoint_t legit{};
  ASSERT_GE(legit.decode(sp_signed.data(), 0, static_cast<int>(sp_signed.size())), 0);
  EXPECT_NE(legit.auth_counter, 0);
  const auto a_legit = std::find_if(rx.acks.begin(), rx.acks.end(), [&](auto& a) { return a.seq == legit.seq; });
  ASSERT_NE(a_legit, rx.acks.end());
  EXPECT_TRUE(a_legit->accepted) << a_legit->error;
  svoc_lcm::grid_event_t legit_ge{};
  ASSERT_GE(legit_ge.decode(ge_signed.data(), 0, static_cast<int>(ge_signed.size())), 0);
  const auto g_legit = std::find_if(rx.gacks.begin(), rx.gacks.end(), [&](auto& a) { return a.seq == legit_ge.seq; });
  ASSERT_NE(g_legit, rx.gacks.end());
  EXPECT_TRUE(g_legit->accepted) << int(g_legit->error);
  const std::int64_t sag_sample = g_legit->sample;

  // 3. Replay: the captured signed bytes again, unchanged.
  ops.publish("SVOC_SETPOINT", sp_signed.data(), static_cast<unsigned>(sp_signed.size()));
  const auto a_replay = next_ack(rx.acks.size());
  EXPECT_EQ(a_replay.seq, legit.seq);
  EXPECT_FALSE(a_replay.accepted);
  EXPECT_EQ(a_replay.error, 6) << "replayed";
  ctl.publish("SVOC_GRID_EVENT", ge_signed.data(), static_cast<unsigned>(ge_signed.size()));
  const auto g_replay = next_gack(rx.gacks.size());
  EXPECT_FALSE(g_replay.accepted);
  EXPECT_EQ(g_replay.error, 6) << "replayed";

  // 4. Tampered: the signed message with a field changed (and a fresh counter), its MAC kept.
  svoc_lcm::setpoint_t tampered = legit;
  tampered.p_w[0] = tampered.p_w[1] = tampered.p_w[2] = 300.0;
  tampered.auth_counter = security::UtimeNow();
  ops.publish("SVOC_SETPOINT", &tampered);
  const auto a_tamper = next_ack(rx.acks.size());
  EXPECT_FALSE(a_tamper.accepted);
  EXPECT_EQ(a_tamper.error, 5) << "bad mac";
  svoc_lcm::grid_event_t tampered_ge = legit_ge;
  tampered_ge.phases[0] = 1;  // phase a as well
  tampered_ge.residual_pu = 0.1;
  ctl.publish("SVOC_GRID_EVENT", &tampered_ge);
  const auto g_tamper = next_gack(rx.gacks.size());
  EXPECT_FALSE(g_tamper.accepted);
  EXPECT_EQ(g_tamper.error, 5) << "bad mac";
  // The signed setpoint moved to the grid-event channel: the MAC covers the channel name.
  ctl.publish("SVOC_GRID_EVENT", sp_signed.data(), static_cast<unsigned>(sp_signed.size()));
  const auto g_moved = next_gack(rx.gacks.size());
  EXPECT_FALSE(g_moved.accepted);
  EXPECT_EQ(g_moved.error, 5) << "bad mac (wrong channel)";

  // 5. Stale: correctly signed, but its counter is 10 s old (outside the 5 s window).
  svoc_lcm::setpoint_t stale = legit;
  stale.seq = 103;
  stale.p_w[0] = stale.p_w[1] = stale.p_w[2] = 300.0;
  test_signer.SignWithCounter("SVOC_SETPOINT", &stale, security::UtimeNow() - 10'000'000);
  ops.publish("SVOC_SETPOINT", &stale);
  const auto a_stale = next_ack(rx.acks.size());
  EXPECT_EQ(a_stale.seq, 103);
  EXPECT_FALSE(a_stale.accepted);
  EXPECT_EQ(a_stale.error, 7) << "stale";
  // 6. Reset: a forged one is rejected before the controller sees it; a signed one gets through
  //    authentication (and is then refused by the controller: nothing is tripped).
  auto next_rack = [&](std::size_t n_before) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (rx.racks.size() <= n_before && std::chrono::steady_clock::now() < until) pump(5);
    svoc_lcm::reset_ack_t none{};
    none.error = -1;
    return rx.racks.size() > n_before ? rx.racks[n_before] : none;
  };
  svoc_lcm::reset_t rs{};
  rs.seq = 301;
  ops.publish("SVOC_RESET", &rs);
  const auto r_forged = next_rack(rx.racks.size());
  EXPECT_EQ(r_forged.seq, 301);
  EXPECT_FALSE(r_forged.accepted);
  EXPECT_EQ(r_forged.error, 4) << "unauthenticated";
  rs.seq = 302;
  test_signer.Sign("SVOC_RESET", &rs);
  const auto r_signed_n = rx.racks.size();
  ops.publish("SVOC_RESET", &rs);
  const auto r_signed = next_rack(r_signed_n);
  EXPECT_EQ(r_signed.seq, 302);
  EXPECT_EQ(r_signed.error, 1) << "authenticated; refused by the controller only because nothing is tripped";
  pump(300);  // a status with every count

  // Counted in status_t (while running; the final status repeats them).
  const svoc_lcm::status_t srt = rx.rt, spl = rx.plant;
  EXPECT_EQ(srt.auth_rejected_unauthenticated, 2) << "setpoint + reset";
  EXPECT_EQ(srt.auth_rejected_bad_mac, 1);
  EXPECT_EQ(srt.auth_rejected_replayed, 1);
  EXPECT_EQ(srt.auth_rejected_stale, 1);
  EXPECT_EQ(srt.setpoints_accepted, 1) << "only svoc-fault's";
  EXPECT_EQ(srt.setpoints_rejected, 0) << "auth rejections never reach the controller's validation";
  EXPECT_EQ(spl.auth_rejected_unauthenticated, 1);
  EXPECT_EQ(spl.auth_rejected_bad_mac, 2);
  EXPECT_EQ(spl.auth_rejected_replayed, 1);
  EXPECT_EQ(spl.auth_rejected_stale, 0);
  EXPECT_EQ(spl.grid_events_applied, 1) << "only svoc-fault's";

  // Let the run finish.
  int rc_rt = -1, rc_plant = -1;
  while (rc_rt < 0 || rc_plant < 0) {
    pump(50);
    int st = 0;
    if (rc_rt < 0 && waitpid(rt.pid, &st, WNOHANG) == rt.pid) rc_rt = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    if (rc_plant < 0 && waitpid(plant.pid, &st, WNOHANG) == plant.pid) rc_plant = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  }
  pump(200);
  const std::string rt_out = Slurp(dir + "/rt.out"), plant_out = Slurp(dir + "/plant.out");
  EXPECT_EQ(rc_rt, 0) << rt_out;
  EXPECT_EQ(rc_plant, 0) << plant_out;
  EXPECT_EQ(rx.rt.state, 3);
  EXPECT_EQ(rx.rt.auth_rejected_unauthenticated + rx.rt.auth_rejected_bad_mac + rx.rt.auth_rejected_replayed +
                rx.rt.auth_rejected_stale, 5);
  // Each rejection on stderr, with its reason.
  for (const char* r : {"unauthenticated", "bad mac", "replayed", "stale"}) {
    EXPECT_NE(rt_out.find(std::string("REJECTED: ") + r), std::string::npos) << r << "\n" << rt_out;
  }
  for (const char* r : {"unauthenticated", "bad mac", "replayed"}) {
    EXPECT_NE(plant_out.find(std::string("REJECTED: ") + r), std::string::npos) << r << "\n" << plant_out;
  }

  // Nothing changed by the rejected ones: the P target was 100 W per phase, then svoc-fault's 50 W,
  // never 300 W; phase a's grid voltage never left nominal, phase b went to 0.8 pu (svoc-fault's sag).
  ASSERT_GT(rx.telem.size(), 1000u);
  std::size_t p100 = 0, p50 = 0, other = 0;
  for (const auto& t : rx.telem) {
    for (int x = 0; x < 3; ++x) {
      if (std::abs(t.p_target_w[x] - 100.0) < 1e-9) {
        ++p100;
      } else if (std::abs(t.p_target_w[x] - 50.0) < 1e-9) {
        ++p50;
      } else {
        ++other;
      }
    }
  }
  EXPECT_EQ(other, 0u) << "P target other than 100 W (initial) or 50 W (svoc-fault)";
  EXPECT_GT(p100, 0u);
  EXPECT_GT(p50, 0u);
  const double ts = 50e-6, vpk = 50.0 * std::sqrt(2.0);
  double va_min_peak = 1e9, vb_peak_after = 0.0;
  for (std::size_t k = 0; k + 20 <= rx.telem.size(); k += 20) {  // 20 samples at 1 kHz = one 50 Hz cycle
    double pa = 0.0, pb = 0.0;
    for (std::size_t i = k; i < k + 20; ++i) {
      pa = std::max(pa, std::abs(rx.telem[i].v_grid_v[0]));
      pb = std::max(pb, std::abs(rx.telem[i].v_grid_v[1]));
    }
    va_min_peak = std::min(va_min_peak, pa);
    if (rx.telem[k].t_s > static_cast<double>(sag_sample) * ts + 0.05) vb_peak_after = std::max(vb_peak_after, pb);
  }
  EXPECT_GT(va_min_peak / vpk, 0.98) << "phase-a grid voltage stayed nominal (forged / tampered faults not applied)";
  EXPECT_NEAR(vb_peak_after / vpk, 0.8, 0.02) << "phase-b sag from svoc-fault applied";
  std::printf("auth: svoc-rt rejected unauthenticated %lld, bad_mac %lld, replayed %lld, stale %lld, accepted %lld; "
              "svoc-plant rejected unauthenticated %lld, bad_mac %lld, replayed %lld, applied %lld; "
              "phase-a min cycle peak %.3f pu, phase-b after the sag %.3f pu\n",
              (long long)srt.auth_rejected_unauthenticated, (long long)srt.auth_rejected_bad_mac,
              (long long)srt.auth_rejected_replayed, (long long)srt.auth_rejected_stale, (long long)srt.setpoints_accepted,
              (long long)spl.auth_rejected_unauthenticated, (long long)spl.auth_rejected_bad_mac,
              (long long)spl.auth_rejected_replayed, (long long)spl.grid_events_applied, va_min_peak / vpk, vb_peak_after / vpk);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace svoc::test
