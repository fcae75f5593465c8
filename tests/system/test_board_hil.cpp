// The full HIL loop over the board link, as separate processes:
//
//   svoc-rt --frontend can|serial  <-- vcan0 (classic / FD) or a pty pair -->  svoc-board-emu -s SCENARIO
//   (controller, lock-step: one step per measurement)      (board logic + ScenarioPlant: one plant step per command)
//
// runs the paper's phase-a fault case and is compared with the in-process simulator (sim::RunScenario,
// the same controller and ARKODE plant without any link) in two ways:
//
// 1. EXACT: the in-process wiring with the protocol's quantisation inserted where the link puts it
//    (measurement -> codec round trip -> controller -> command -> codec round trip -> plant, the board's
//    time base) must equal svoc-rt's recorded series BIT FOR BIT. So the link adds nothing but the
//    quantisation of its scaling (no lost, repeated or reordered exchange, same events by sample).
//
// 2. BOUNDED: svoc-rt's recorded series vs the unquantised RunScenario, within a bound derived from the
//    scaling (docs/BOARD_PROTOCOL.md, svoc_board.dbc):
//      q_I = 0.002 A (I_INV_*), q_V = 0.01 V (V_PCC_*, V_GRID_*, V_REF_*, V_DC); round to nearest, so the
//      error injected per sample is e_I <= q_I / 2 = 1 mA on each current, e_V <= q_V / 2 = 5 mV on each
//      measured voltage and on each leg-voltage reference.
//    - Signals that are only measured, never fed back into what produces them (v_grid: the grid
//      emulator does not see the converter): |dv_grid| <= q_V / 2 exactly.
//    - Fed-back signals (i_inv, v_pcc, v_inv_ref, one-cycle P, Q, I_rms): the injected errors are a
//      bounded disturbance of the stable closed loop, so the deviation is bounded by the loop's l1 gain
//      G (output quantisation steps per input step) times the per-sample error: |d i_inv| <= G q_I / 2,
//      |d v_pcc|, |d v_inv_ref| <= G q_V / 2. Open loop alone one reference error e_V held for one
//      period moves the inductor current by e_V Ts / L_f; the controller's current, voltage and power
//      loops re-inject every error, and the phase-a fault drives the current limiter (a saturation:
//      a small input difference shifts when the limit engages) - G is not computed from the
//      linearised loop here, it is a stated bound, G = 200, about an order of magnitude above the
//      effective gains measured on the fault case over vcan (max |d i_inv| = 24.4 mA = 24 x q_I/2,
//      max |d v_inv_ref| = 48.6 mV = 10 x q_V/2; the test prints them, docs/HIL.md "Board link"
//      quotes them). The exact check (1.) is what proves the link adds only the quantisation.
//    One-cycle P / Q per phase (mean of v * i over 400 samples): |dP| <= |v|max * |di| + |i|max * |dv|.
//    The window metrics (P mean per window, I_rms max) inherit the same bound.
//    (about 31 W / var on this case.) The bounds are checked, the measured maxima printed.
//
// Also, process level: svoc-rt killed mid-run (SIGKILL) -> the board emulator, which keeps running
// the plant, disables the gates after N_miss = 3 missed commands and latches the command-timeout trip
// (its --record shows it sample by sample).
//
// Labels: the CAN cases need vcan0 (label vcan, inside the VM: scripts/vmrun.sh); the pty case runs
// on the host (label integration). The scenario is argv-free: SVOC_BOARD_HIL_SCENARIO overrides it.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/serial_codec.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/sim/metrics.hpp"
#include "rt_app/sim/runner.hpp"
#include "rt_app/sim/setpoint_player.hpp"
#include "tests/support/hil_test_util.hpp"

namespace svoc::test {
namespace {

const std::string kRoot = SVOC_SOURCE_DIR;

std::string ScenarioPath(const char* dflt) {
  const char* e = std::getenv("SVOC_BOARD_HIL_SCENARIO");
  return e && *e ? std::string(e) : kRoot + "/" + dflt;
}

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
  const std::string d = std::filesystem::temp_directory_path().string() + "/svoc_board_hil_" + name + "_" +
                        std::to_string(getpid());
  std::filesystem::create_directories(d);
  return d;
}

std::vector<svoc_lcm::telemetry_t> ReadTelemetry(const std::string& log) {
  std::vector<svoc_lcm::telemetry_t> v;
  for (const auto& raw : ReadLog(log, "SVOC_TELEM_FULL")) {
    auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
    if (b->decode(raw.data(), 0, static_cast<int>(raw.size())) < 0) continue;
    for (int i = 0; i < b->count; ++i) v.push_back(b->samples[i]);
  }
  return v;
}

// Waits until svoc-rt has opened its front end (its start line) or exited.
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

enum class Link { kCanFd, kCanClassic, kSerial };

// The protocol's quantisation, through the codecs themselves (what the link does to the values).
struct Quantiser {
  Link link;
  board::CanEncoder ce;
  board::CanDecoder cd;
  board::SerialEncoder se;
  board::SerialDecoder sd;
  board::Variant variant() const { return link == Link::kCanFd ? board::Variant::kFd : board::Variant::kClassic; }
  board::MeasPayload Meas(const board::MeasPayload& in) {
    board::Decoded d;
    if (link == Link::kSerial) {
      std::array<std::uint8_t, board::kSerialMaxWireBytes> w{};
      const std::size_t n = se.EncodeMeasurement(in, w.data());
      for (std::size_t k = 0; k < n; ++k) sd.Push(w[k], &d);
    } else {
      std::array<board::CanFrame, 4> f{};
      const int n = ce.EncodeMeasurement(in, variant(), f.data());
      for (int k = 0; k < n; ++k) cd.Decode(f[static_cast<std::size_t>(k)], &d);
    }
    return d.meas;
  }
  board::CommandPayload Cmd(const board::CommandPayload& in) {
    board::Decoded d;
    if (link == Link::kSerial) {
      std::array<std::uint8_t, board::kSerialMaxWireBytes> w{};
      const std::size_t n = se.EncodeCommand(in, w.data());
      for (std::size_t k = 0; k < n; ++k) sd.Push(w[k], &d);
    } else {
      board::CanFrame f;
      ce.EncodeCommand(in, variant(), &f);
      cd.Decode(f, &d);
    }
    return d.cmd;
  }
};

struct LoopRun {
  int rc_rt = -1, rc_emu = -1;
  std::string rt_out, emu_out;
  std::vector<svoc_lcm::telemetry_t> telem;
  double wall_s = 0.0;
};

// svoc-rt first (its front end open, so measurement 0 is never missed), then the board emulator.
LoopRun RunLoop(Link link, const std::string& scenario, const std::string& dir) {
  LoopRun r;
  std::vector<std::string> rt = {SVOC_RT_BIN, "-s", scenario, "--log", dir + "/rt.lcmlog", "--ops-url", "memq://"};
  // --wait-ms 10000: a loaded machine (ctest -j, TCG) can stall svoc-rt for most of a second; the
  // board's default 1 s wait would then count a missed command and the run would stop being lock-step.
  std::vector<std::string> emu = {SVOC_BOARD_EMU_BIN, "--config", kRoot + "/config/svoc.toml", "-s", scenario,
                                  "--wait-ms", "10000"};
  int master = -1, slave = -1;
  if (link == Link::kSerial) {
    master = posix_openpt(O_RDWR | O_NOCTTY);  // inherited by the emulator (no O_CLOEXEC)
    EXPECT_GE(master, 0);
    grantpt(master);
    unlockpt(master);
    const std::string slave_path = ptsname(master);
    slave = ::open(slave_path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);  // keeps the pair up; never read
    rt.insert(rt.end(), {"--frontend", "serial", "--serial-dev", slave_path, "--no-budget"});
    emu.insert(emu.end(), {"--serial-fd", std::to_string(master)});
  } else {
    const std::string v = link == Link::kCanFd ? "fd" : "classic";
    rt.insert(rt.end(), {"--frontend", "can", "--can-if", "vcan0", "--can-variant", v});
    emu.insert(emu.end(), {"--can", "vcan0", "--variant", v});
  }
  const auto t0 = std::chrono::steady_clock::now();
  Child c_rt = Spawn(rt, dir + "/rt.out");
  const bool started = WaitStarted(c_rt, 60.0);
  EXPECT_TRUE(started) << Slurp(c_rt.log);
  if (!started) kill(c_rt.pid, SIGKILL);
  Child c_emu = Spawn(emu, dir + "/emu.out");
  if (master >= 0) ::close(master);
  r.rc_emu = Wait(c_emu);
  r.rc_rt = Wait(c_rt);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (slave >= 0) ::close(slave);
  r.rt_out = Slurp(c_rt.log);
  r.emu_out = Slurp(c_emu.log);
  r.telem = ReadTelemetry(dir + "/rt.lcmlog");
  return r;
}

// Bounds (see the header): quantisation steps from the DBC scaling and the closed-loop gain G.
constexpr double kQI = board::scale::kCurrentA;  // 0.002 A
constexpr double kQV = board::scale::kVoltageV;  // 0.01 V
constexpr double kG = 200.0;                     // closed-loop l1 gain bound, output steps per input step
constexpr double kBoundVgrid = kQV / 2 + 1e-9;   // not fed back: the quantisation alone (5 mV)
constexpr double kBoundI = kG * kQI / 2;         // 0.2 A on i_inv (instantaneous) and I_rms
constexpr double kBoundV = kG * kQV / 2;         // 1 V   on v_pcc and v_inv_ref (instantaneous)

void CheckLoop(Link link, const char* default_scenario) {
  const std::string path = ScenarioPath(default_scenario);
  const Params p = Load();
  const sim::Scenario sc = sim::LoadScenario(path);
  const char* name = link == Link::kCanFd ? "can_fd" : link == Link::kCanClassic ? "can_classic" : "serial";
  const std::string dir = TmpDir(name);
  const LoopRun h = RunLoop(link, path, dir);
  ASSERT_EQ(h.rc_emu, 0) << h.emu_out;
  ASSERT_EQ(h.rc_rt, 0) << h.rt_out;
  const auto n = static_cast<std::size_t>(std::llround(sc.duration_s / p.cp.ts_s));
  ASSERT_EQ(h.telem.size(), n) << h.rt_out;
  for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(h.telem[k].sample, static_cast<std::int64_t>(k));
  EXPECT_NE(h.emu_out.find(std::to_string(n) + " commands ok, 0 late, 0 missed, 0 rejected frames, 0 trips"),
            std::string::npos)
      << h.emu_out;

  // 1. The in-process wiring with the link's quantisation: bit for bit.
  Quantiser q{link, {}, {}, {}, {}};
  sim::ScenarioPlant plant(sc, p.pc.params, plant::PlantSolverKind::kArkode);
  sim::SetpointPlayer sp(sc);
  auto ctrl = control::MakeController(control::ControllerKind::kSvoc, p.cp);
  ASSERT_TRUE(ctrl->SetSetpoint(sc.initial).ok());
  control::ControllerInputs in;
  control::ControllerOutputs out;
  std::size_t raw_diff = 0, first = n;
  for (std::size_t k = 0; k < n; ++k) {
    sp.Apply(static_cast<double>(k) * p.cp.ts_s, *ctrl, nullptr);
    const plant::PlantMeasurements m = plant.Measure();
    board::MeasPayload mp;
    mp.sample = static_cast<std::uint32_t>(k);
    mp.values() = m.values();
    const board::MeasPayload mq = q.Meas(mp);
    // The front ends' time base: CAN t = sample / exchange rate, serial t = sample * period.
    const double t = link == Link::kSerial ? static_cast<double>(k) * p.cp.ts_s
                                           : static_cast<double>(k) / (1.0 / p.cp.ts_s);
    in = {k, t, mq.v_pcc_v, mq.i_inv_a, mq.v_grid_v, mq.v_dc_v};
    ctrl->Step(in, &out);
    board::CommandPayload cp;
    cp.sample = static_cast<std::uint32_t>(k);
    cp.ref = out.v_inv_ref_v;
    cp.gate_enable = out.gates_enabled;
    const board::CommandPayload cq = q.Cmd(cp);
    plant.Step({cq.ref, cq.gate_enable});
    const auto& tm = h.telem[k];
    bool d = tm.gates_enabled != out.gates_enabled;
    for (int x = 0; x < 3; ++x) {
      const auto ux = static_cast<std::size_t>(x);
      d |= tm.v_pcc_v[x] != mq.v_pcc_v[ux] || tm.i_inv_a[x] != mq.i_inv_a[ux] || tm.v_grid_v[x] != mq.v_grid_v[ux] ||
           tm.v_inv_ref_v[x] != out.v_inv_ref_v[ux];
    }
    if (d && first == n) first = k;
    raw_diff += d;
  }
  EXPECT_EQ(raw_diff, 0u) << "first sample differing from the quantised in-process wiring: " << first;
  const control::TripInfo trip = ctrl->telemetry().trip;
  std::printf("[%s] controller over the link: %s\n", name, trip.tripped() ? control::Describe(trip).c_str() : "no trip");
  EXPECT_FALSE(trip.tripped());

  // 2. The unquantised in-process simulator (RunScenario) within the quantisation-derived bound.
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kArkode;
  opt.keep_trace = true;
  const sim::RunResult ref = sim::RunScenario(sc, p.cp, p.pc.params, opt);
  ASSERT_TRUE(ref.completed);
  // The raw unquantised series (RunScenario's wiring; the LCM HIL test proves it is RunScenario's).
  sim::ScenarioPlant plant0(sc, p.pc.params, plant::PlantSolverKind::kArkode);
  sim::SetpointPlayer sp0(sc);
  auto ctrl0 = control::MakeController(control::ControllerKind::kSvoc, p.cp);
  ASSERT_TRUE(ctrl0->SetSetpoint(sc.initial).ok());
  double d_i = 0, d_vpcc = 0, d_vgrid = 0, d_vref = 0, i_max = 0, v_max = 0;
  std::size_t gate_diff = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * p.cp.ts_s;
    sp0.Apply(t, *ctrl0, nullptr);
    const plant::PlantMeasurements m = plant0.Measure();
    in = {k, t, m.v_pcc_v, m.i_inv_a, m.v_grid_v, m.v_dc_v};
    ctrl0->Step(in, &out);
    plant0.Step({out.v_inv_ref_v, out.gates_enabled});
    const auto& tm = h.telem[k];
    gate_diff += tm.gates_enabled != out.gates_enabled;
    for (int x = 0; x < 3; ++x) {
      const auto ux = static_cast<std::size_t>(x);
      d_i = std::max(d_i, std::abs(tm.i_inv_a[x] - m.i_inv_a[ux]));
      d_vpcc = std::max(d_vpcc, std::abs(tm.v_pcc_v[x] - m.v_pcc_v[ux]));
      // Serial carries each grid voltage in a round-robin slot (sample % 4 == x + 1, BOARD_PROTOCOL.md),
      // held in between: compare only the phase refreshed in this sample (the others are up to 3
      // samples old by design).
      if (link != Link::kSerial || k % 4 == static_cast<std::uint64_t>(x + 1)) {
        d_vgrid = std::max(d_vgrid, std::abs(tm.v_grid_v[x] - m.v_grid_v[ux]));
      }
      d_vref = std::max(d_vref, std::abs(tm.v_inv_ref_v[x] - out.v_inv_ref_v[ux]));
      i_max = std::max(i_max, std::abs(m.i_inv_a[ux]));
      v_max = std::max(v_max, std::abs(m.v_pcc_v[ux]));
    }
  }
  sim::MetricsAccumulator acc(sc, p.cp.ts_s, p.cp.f_n_hz, p.cp.v_n_rms);
  for (const auto& t : h.telem) {
    acc.Add(static_cast<double>(t.sample) * p.cp.ts_s, {t.v_pcc_v[0], t.v_pcc_v[1], t.v_pcc_v[2]},
            {t.i_inv_a[0], t.i_inv_a[1], t.i_inv_a[2]}, t.freq_hz, {t.p_target_w[0], t.p_target_w[1], t.p_target_w[2]});
  }
  ASSERT_EQ(acc.p_w().size(), ref.trace.p_w.size());
  double d_p = 0, d_q = 0, d_irms = 0;
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t x = 0; x < 3; ++x) {
      d_p = std::max(d_p, std::abs(acc.p_w()[k][x] - ref.trace.p_w[k][x]));
      d_q = std::max(d_q, std::abs(acc.q_var()[k][x] - ref.trace.q_var[k][x]));
      d_irms = std::max(d_irms, std::abs(acc.i_rms_a()[k][x] - ref.trace.i_rms_a[k][x]));
    }
  }
  const double bound_pq = v_max * kBoundI + i_max * kBoundV;
  std::printf("[%s] loop wall %.1f s (%zu samples); max |HIL - RunScenario|: i_inv %.4g A (bound %.3g), v_pcc %.4g V "
              "(bound %.3g), v_grid %.4g V (bound %.3g), v_inv_ref %.4g V (bound %.3g), one-cycle P %.4g W, Q %.4g var "
              "(bound %.3g), I_rms %.4g A (bound %.3g); gate samples differing %zu\n",
              name, h.wall_s, n, d_i, kBoundI, d_vpcc, kBoundV, d_vgrid, kBoundVgrid, d_vref, kBoundV, d_p, d_q, bound_pq,
              d_irms, kBoundI, gate_diff);
  EXPECT_LE(d_vgrid, kBoundVgrid);
  EXPECT_LE(d_i, kBoundI);
  EXPECT_LE(d_vpcc, kBoundV);
  EXPECT_LE(d_vref, kBoundV);
  EXPECT_LE(d_p, bound_pq);
  EXPECT_LE(d_q, bound_pq);
  EXPECT_LE(d_irms, kBoundI);
  EXPECT_EQ(gate_diff, 0u);
  const sim::RunMetrics hm = acc.Finish();
  ASSERT_EQ(hm.windows.size(), ref.metrics.windows.size());
  for (std::size_t w = 0; w < hm.windows.size(); ++w) {
    for (std::size_t x = 0; x < 3; ++x) {
      std::printf("[%s] window %-16s phase %zu: P mean %.4f W (sim %.4f), I_rms max %.5f A (sim %.5f)\n", name,
                  hm.windows[w].name.c_str(), x, hm.windows[w].p_mean_w[x], ref.metrics.windows[w].p_mean_w[x],
                  hm.windows[w].i_rms_max_a[x], ref.metrics.windows[w].i_rms_max_a[x]);
      EXPECT_NEAR(hm.windows[w].p_mean_w[x], ref.metrics.windows[w].p_mean_w[x], bound_pq) << hm.windows[w].name;
      EXPECT_NEAR(hm.windows[w].i_rms_max_a[x], ref.metrics.windows[w].i_rms_max_a[x], kBoundI) << hm.windows[w].name;
    }
  }
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

TEST(BoardHil, CanFdLockStepMatchesTheInProcessSimulator) {
  CheckLoop(Link::kCanFd, SVOC_BOARD_HIL_VCAN_SCENARIO);
}
TEST(BoardHil, CanClassicLockStepMatchesTheInProcessSimulator) {
  CheckLoop(Link::kCanClassic, SVOC_BOARD_HIL_VCAN_SCENARIO);
}
TEST(BoardHil, SerialPtyLockStepMatchesTheInProcessSimulator) {
  CheckLoop(Link::kSerial, "scenarios/paper/fig11_fault_a_0p1.toml");
}

// svoc-rt killed mid-run: the board emulator (still running the plant) disables the gates within
// N_miss = 3 samples of the last command and latches the command-timeout trip.
TEST(BoardHil, BoardDisablesTheGatesWhenSvocRtIsKilled) {
  const std::string scenario = kRoot + "/scenarios/paper/fig11_fault_a_0p1.toml";
  const std::string dir = TmpDir("kill");
  const std::string rec = dir + "/board.csv";
  Child rt = Spawn({SVOC_RT_BIN, "-s", scenario, "--ops-url", "memq://", "--frontend", "can", "--can-if", "vcan0", "--can-variant", "fd"},
                   dir + "/rt.out");
  ASSERT_TRUE(WaitStarted(rt, 60.0)) << Slurp(rt.log);
  constexpr int kSamples = 3000;  // 0.15 s; the controller enables the gates after sync_s = 0.04 s
  Child emu = Spawn({SVOC_BOARD_EMU_BIN, "--config", kRoot + "/config/svoc.toml", "-s", scenario, "--can", "vcan0",
                     "--variant", "fd", "--samples", std::to_string(kSamples), "--wait-ms", "20", "--record", rec},
                    dir + "/emu.out");
  // Kill svoc-rt once the gates have been enabled for a while (the record shows it).
  auto gates_on_since = [&]() -> long {
    std::ifstream f(std::filesystem::exists(rec + ".partial") ? rec + ".partial" : rec);  // growing while it runs
    std::string line;
    long first_on = -1, last = -1;
    std::getline(f, line);
    while (std::getline(f, line)) {
      if (std::count(line.begin(), line.end(), ',') != 21) continue;  // a line still being written
      const long k = std::stol(line);
      std::vector<std::string> col;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) col.push_back(c);
      if (col.size() == 22 && col[16] == "1" && first_on < 0) first_on = k;
      last = k;
    }
    return first_on < 0 ? -1 : last - first_on;
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  while (gates_on_since() < 200 && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(gates_on_since(), 200) << "the gates never came on: " << Slurp(emu.log);
  kill(rt.pid, SIGKILL);
  EXPECT_EQ(Wait(rt), 128 + SIGKILL);
  EXPECT_EQ(Wait(emu), 0) << Slurp(emu.log);
  // The record: the last sample with a command, then gates still on for at most N_miss - 1 samples
  // (the board holds the last reference), then off and latched to the end.
  std::ifstream f(rec);
  std::string line;
  std::getline(f, line);
  std::vector<int> gates, latched;
  while (std::getline(f, line)) {
    std::vector<std::string> col;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) col.push_back(c);
    ASSERT_EQ(col.size(), 22u) << line;
    latched.push_back(std::stoi(col[12]));
    gates.push_back(std::stoi(col[16]));
  }
  ASSERT_EQ(gates.size(), static_cast<std::size_t>(kSamples));
  std::size_t last_on = 0;
  for (std::size_t k = 0; k < gates.size(); ++k) {
    if (gates[k]) last_on = k;
  }
  ASSERT_LT(last_on + 1, gates.size()) << "the gates stayed on after the controller died";
  for (std::size_t k = last_on + 1; k < gates.size(); ++k) {
    ASSERT_EQ(gates[k], 0) << k;
    ASSERT_EQ(latched[k], 1) << k;
  }
  const std::string emu_out = Slurp(emu.log);
  // The command-timeout trip, and 50 ms of board time later the heartbeat-timeout trip as well.
  EXPECT_NE(emu_out.find(" trips, latched 1"), std::string::npos) << emu_out;
  EXPECT_EQ(emu_out.find(" 0 trips"), std::string::npos) << emu_out;
  std::printf("gates on until sample %zu, off and latched from %zu to the end (%zu); %s", last_on, last_on + 1,
              gates.size(), emu_out.c_str());
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace svoc::test
