// The microgrid over real LCM udpm (run inside scripts/netns.sh): one svoc-plant and N svoc-rt
// processes (svoc-rt --inverter k, each on its own channels) in lock-step. The recorded time series of
// every inverter must equal the in-process microgrid run's (svoc-sim's RunMicrogrid, same controllers,
// same ARKODE network) BIT FOR BIT; one svoc-rt ending early stops the run, naming that inverter; the
// operator's island / reconnect (svoc-fault) reach the plant's breaker, signed, answered, and a
// reconnection is refused while the synchronism check is outside its windows.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "tests/support/auth_test_util.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/config/controller_config.hpp"
#include "tests/support/hil_test_util.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/sim/metrics.hpp"
#include "rt_app/sim/microgrid_runner.hpp"

namespace svoc::test {
namespace {

const std::string kRoot = SVOC_SOURCE_DIR;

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

std::vector<svoc_lcm::telemetry_t> ReadTelemetry(const std::string& log, const std::string& channel) {
  std::vector<svoc_lcm::telemetry_t> v;
  for (const auto& raw : ReadLog(log, channel)) {
    auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
    if (b->decode(raw.data(), 0, static_cast<int>(raw.size())) < 0) continue;
    for (int i = 0; i < b->count; ++i) v.push_back(b->samples[i]);
  }
  return v;
}

struct MicrogridRun {
  int rc_plant = -1;
  std::vector<int> rc_rt;
  std::string plant_out;
  std::vector<std::string> rt_out;
};

// svoc-plant and one svoc-rt per inverter; rt_extra[k]: more arguments for inverter k + 1.
MicrogridRun RunProcesses(const std::string& scenario, const std::string& dir, int n,
                          const std::vector<std::vector<std::string>>& rt_extra = {}) {
  MicrogridRun h;
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", scenario, "--solver", "arkode"}, dir + "/plant.out");
  std::vector<Child> rts;
  for (int k = 1; k <= n; ++k) {
    std::vector<std::string> a{SVOC_RT_BIN, "-q", "-s", scenario, "--inverter", std::to_string(k), "--log",
                               dir + "/rt_" + std::to_string(k) + ".lcmlog"};
    if (static_cast<std::size_t>(k) <= rt_extra.size()) a.insert(a.end(), rt_extra[k - 1].begin(), rt_extra[k - 1].end());
    rts.push_back(Spawn(a, dir + "/rt_" + std::to_string(k) + ".out"));
  }
  for (const Child& c : rts) {
    h.rc_rt.push_back(Wait(c));
    h.rt_out.push_back(Slurp(c.log));
  }
  h.rc_plant = Wait(plant);
  h.plant_out = Slurp(plant.log);
  return h;
}

// Every inverter's log against the in-process run: every sample once, in order, and its one-cycle P,
// Q, I (functions of the measured v_pcc, i_inv of every sample) equal bit for bit.
void ExpectEqualsInProcess(const std::string& path, const std::string& dir, int n) {
  const Params p = Load();
  const sim::Scenario sc = sim::LoadScenario(path);
  ASSERT_EQ(static_cast<int>(sc.microgrid.inverters.size()), n);
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kArkode;
  opt.keep_trace = true;
  const sim::MicrogridRunResult ref = sim::RunMicrogrid(sc, p.cp, p.pc, opt);
  ASSERT_TRUE(ref.completed);
  const auto samples = static_cast<std::size_t>(std::llround(sc.duration_s / p.cp.ts_s));
  for (int k = 1; k <= n; ++k) {
    const std::string channel = io::lcm_channels::ChannelsOf(k, n).telemetry_full;
    const auto telem = ReadTelemetry(dir + "/rt_" + std::to_string(k) + ".lcmlog", channel);
    ASSERT_EQ(telem.size(), samples) << "inverter " << k << " (" << channel << ")";
    sim::MetricsAccumulator acc(sc, p.cp.ts_s, p.cp.f_n_hz, p.cp.v_n_rms);
    for (std::size_t s = 0; s < samples; ++s) {
      ASSERT_EQ(telem[s].seq, static_cast<std::int64_t>(s));
      ASSERT_EQ(telem[s].sample, static_cast<std::int64_t>(s));
      const auto& t = telem[s];
      acc.Add(static_cast<double>(t.sample) * p.cp.ts_s, {t.v_pcc_v[0], t.v_pcc_v[1], t.v_pcc_v[2]},
              {t.i_inv_a[0], t.i_inv_a[1], t.i_inv_a[2]}, t.freq_hz, {t.p_target_w[0], t.p_target_w[1], t.p_target_w[2]});
    }
    const sim::Trace& tr = ref.inverters[static_cast<std::size_t>(k - 1)].trace;
    ASSERT_EQ(tr.p_w.size(), samples);
    std::size_t diff = 0, first = samples;
    for (std::size_t s = 0; s < samples; ++s) {
      const bool d = acc.p_w()[s] != tr.p_w[s] || acc.q_var()[s] != tr.q_var[s] || acc.i_rms_a()[s] != tr.i_rms_a[s];
      if (d && first == samples) first = s;
      diff += d;
    }
    EXPECT_EQ(diff, 0u) << "inverter " << k << ": samples whose one-cycle P/Q/I differ from svoc-sim, first " << first;
  }
}

TEST(HilMicrogrid, TwoInverterProcessesInLockStepEqualTheInProcessMicrogridBitForBit) {
  const std::string path = kRoot + "/scenarios/microgrid/island_two_equal.toml";
  const std::string dir = TmpDir("mg2");
  UseTestKey(dir);
  const MicrogridRun h = RunProcesses(path, dir, 2);
  ASSERT_EQ(h.rc_plant, 0) << h.plant_out;
  for (int k = 0; k < 2; ++k) ASSERT_EQ(h.rc_rt[k], 0) << "inverter " << k + 1 << ": " << h.rt_out[k];
  EXPECT_NE(h.plant_out.find("inverters=2"), std::string::npos) << h.plant_out;
  ExpectEqualsInProcess(path, dir, 2);
  std::filesystem::remove_all(dir);
}

// N = 1: the single-inverter channel names (SVOC_MEAS, SVOC_CMD, SVOC_TELEM_FULL ...), bit for bit too.
TEST(HilMicrogrid, OneInverterMicrogridKeepsTheSingleInverterChannelsAndEqualsTheInProcessRun) {
  const std::string path = kRoot + "/scenarios/microgrid/island_load_step.toml";
  const std::string dir = TmpDir("mg1");
  UseTestKey(dir);
  const MicrogridRun h = RunProcesses(path, dir, 1);
  ASSERT_EQ(h.rc_plant, 0) << h.plant_out;
  ASSERT_EQ(h.rc_rt[0], 0) << h.rt_out[0];
  EXPECT_EQ(io::lcm_channels::ChannelsOf(1, 1).telemetry_full, "SVOC_TELEM_FULL");
  ExpectEqualsInProcess(path, dir, 1);
  std::filesystem::remove_all(dir);
}

// Inverter 2 ends its run after 4000 samples (its signed end-of-run status): the plant stops the
// run at once (failed, nothing stepped any more: every inverter's gates off), naming inverter 2 and
// its channel; inverter 1's svoc-rt ends on the plant's announcement, not ok.
TEST(HilMicrogrid, OneInverterProcessEndingEarlyStopsTheRunAndTheMessageNamesIt) {
  const std::string path = kRoot + "/scenarios/microgrid/island_two_equal.toml";
  const std::string dir = TmpDir("mgstop");
  UseTestKey(dir);
  const auto t0 = std::chrono::steady_clock::now();
  const MicrogridRun h = RunProcesses(path, dir, 2, {{}, {"--steps", "4000"}});
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(h.rc_plant, 1) << h.plant_out;
  EXPECT_NE(h.plant_out.find("svoc-rt of inverter 2 (SVOC_CMD_2)"), std::string::npos) << h.plant_out;
  EXPECT_NE(h.plant_out.find("before the scenario's end"), std::string::npos) << h.plant_out;
  EXPECT_EQ(h.rc_rt[1], 0) << h.rt_out[1];  // it did what it was told: 4000 samples
  EXPECT_NE(h.rc_rt[0], 0) << h.rt_out[0];
  EXPECT_NE(h.rt_out[0].find("svoc-plant announced the end of its run"), std::string::npos) << h.rt_out[0];
  EXPECT_LT(wall, 8.0) << "the end was announced, not waited out (give_up_s)";
  std::filesystem::remove_all(dir);
}

// Inverter 2's svoc-rt killed (SIGKILL: no announcement) mid-run: the plant stops the run once it has
// waited plant_give_up_s (2 s here) for that inverter's answer, naming it; inverter 1's svoc-rt ends on
// the plant's announcement.
TEST(HilMicrogrid, AKilledInverterProcessStopsTheRunAfterTheGiveUpTimeNamingIt) {
  const std::string path = kRoot + "/scenarios/microgrid/island_two_equal.toml";
  const std::string dir = TmpDir("mgkill");
  UseTestKey(dir);
  std::string cfg = Slurp(kRoot + "/config/svoc.toml");
  const std::size_t at = cfg.find("plant_give_up_s = 10.0");
  ASSERT_NE(at, std::string::npos);
  cfg.replace(at, std::string("plant_give_up_s = 10.0").size(), "plant_give_up_s = 2.0");
  {
    std::ofstream(dir + "/svoc.toml") << cfg;
  }
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-c", dir + "/svoc.toml", "-s", path}, dir + "/plant.out");
  Child rt1 = Spawn({SVOC_RT_BIN, "-q", "-s", path, "--inverter", "1"}, dir + "/rt_1.out");
  Child rt2 = Spawn({SVOC_RT_BIN, "-q", "-s", path, "--inverter", "2"}, dir + "/rt_2.out");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(rt2.pid, SIGKILL);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(Wait(rt2), 128 + SIGKILL);
  const int rc_plant = Wait(plant);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int rc_rt1 = Wait(rt1);
  const std::string out = Slurp(plant.log);
  EXPECT_EQ(rc_plant, 1) << out;
  EXPECT_NE(out.find("svoc-rt of inverter 2 (SVOC_CMD_2) did not answer sample"), std::string::npos) << out;
  EXPECT_EQ(out.find("inverter 1 (SVOC_CMD_1) did not answer"), std::string::npos) << out;
  EXPECT_LT(waited, 8.0);
  EXPECT_NE(rc_rt1, 0) << Slurp(rt1.log);
  EXPECT_NE(Slurp(rt1.log).find("svoc-plant announced the end of its run"), std::string::npos) << Slurp(rt1.log);
  std::filesystem::remove_all(dir);
}

// A new key file in dir (as `svoc-fault keygen` writes one).
std::string NewKey(const std::string& dir, const std::string& name) {
  const std::string path = dir + "/" + name;
  std::filesystem::remove(path);
  security::WriteKeyFile(path);
  return path;
}

// Each inverter's channels with their own key: svoc-plant holds inverter k's key (--inverter-key
// k=FILE), svoc-rt --inverter k is given it (--key-file); the grid events keep the bench key. The run
// is the in-process one bit for bit.
TEST(HilMicrogrid, TwoInvertersWithTwoKeysRunAndEqualTheInProcessMicrogridBitForBit) {
  const std::string path = kRoot + "/scenarios/microgrid/island_two_equal.toml";
  const std::string dir = TmpDir("mg2keys");
  UseTestKey(dir);
  const std::string k1 = NewKey(dir, "inverter_1.key"), k2 = NewKey(dir, "inverter_2.key");
  MicrogridRun h;
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", path, "--solver", "arkode", "--inverter-key", "1=" + k1,
                       "--inverter-key", "2=" + k2},
                      dir + "/plant.out");
  Child rt1 = Spawn({SVOC_RT_BIN, "-q", "-s", path, "--inverter", "1", "--key-file", k1, "--log", dir + "/rt_1.lcmlog"},
                    dir + "/rt_1.out");
  Child rt2 = Spawn({SVOC_RT_BIN, "-q", "-s", path, "--inverter", "2", "--key-file", k2, "--log", dir + "/rt_2.lcmlog"},
                    dir + "/rt_2.out");
  ASSERT_EQ(Wait(rt1), 0) << Slurp(rt1.log);
  ASSERT_EQ(Wait(rt2), 0) << Slurp(rt2.log);
  ASSERT_EQ(Wait(plant), 0) << Slurp(plant.log);
  EXPECT_NE(Slurp(plant.log).find("auth_rejected=0"), std::string::npos) << Slurp(plant.log);
  ExpectEqualsInProcess(path, dir, 2);
  std::filesystem::remove_all(dir);
}

// svoc-rt of inverter 2 started with inverter 1's key: its signed status fails the key svoc-plant
// holds for inverter 2, and the plant refuses the run before sample 0, naming inverter 2 and the
// reason (bad mac), within a few status periods, not after plant_give_up_s (10 s); that svoc-rt
// refuses too (the plant's status to inverter 2 fails its key); nothing was stepped.
TEST(HilMicrogrid, AnInverterStartedWithTheOtherInvertersKeyIsRefusedAtOnceNamingIt) {
  const std::string path = kRoot + "/scenarios/microgrid/island_two_equal.toml";
  const std::string dir = TmpDir("mgwrongkey");
  UseTestKey(dir);
  const std::string k1 = NewKey(dir, "inverter_1.key"), k2 = NewKey(dir, "inverter_2.key");
  const auto t0 = std::chrono::steady_clock::now();
  Child plant = Spawn({SVOC_PLANT_BIN, "-s", path, "--inverter-key", "1=" + k1, "--inverter-key", "2=" + k2},
                      dir + "/plant.out");
  Child rt1 = Spawn({SVOC_RT_BIN, "-q", "-s", path, "--inverter", "1", "--key-file", k1}, dir + "/rt_1.out");
  Child rt2 = Spawn({SVOC_RT_BIN, "-s", path, "--inverter", "2", "--key-file", k1}, dir + "/rt_2.out");
  const int rc_plant = Wait(plant);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int rc_rt2 = Wait(rt2), rc_rt1 = Wait(rt1);
  const std::string out = Slurp(plant.log), out2 = Slurp(rt2.log);
  EXPECT_EQ(rc_plant, 1) << out;
  EXPECT_NE(out.find("svoc-rt of inverter 2 (SVOC_CMD_2) refused: its status on SVOC_STATUS_RT_2 fails inverter 2's key "
                     "(bad mac"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find(k2), std::string::npos) << out;
  EXPECT_EQ(out.find("inverter 1 (SVOC_CMD_1) refused"), std::string::npos) << out;
  EXPECT_NE(out.find("steps=0 "), std::string::npos) << out;
  EXPECT_LT(wall, 5.0) << "refused on the key, not waited out (plant_give_up_s = 10 s)";
  EXPECT_EQ(rc_rt2, 1) << out2;
  EXPECT_NE(out2.find("svoc-plant holds another key for inverter 2"), std::string::npos) << out2;
  EXPECT_NE(rc_rt1, 0) << Slurp(rt1.log);  // ended by the plant's (verified) announcement
  std::filesystem::remove_all(dir);
}

// svoc-fault against a running microgrid plant; returns its exit code, its output in *out.
int Fault(const std::string& dir, const std::vector<std::string>& args, std::string* out) {
  std::vector<std::string> a{SVOC_FAULT_BIN};
  a.insert(a.end(), args.begin(), args.end());
  const Child c = Spawn(a, dir + "/fault.out");
  const int rc = Wait(c);
  *out = Slurp(c.log);
  return rc;
}

struct BreakerRun {
  Child plant, rt;
  std::string dir;
};
BreakerRun StartBreakerRun(const std::string& scenario, const std::string& name, const std::string& steps) {
  BreakerRun b;
  b.dir = TmpDir(name);
  UseTestKey(b.dir);
  b.plant = Spawn({SVOC_PLANT_BIN, "-s", scenario, "--steps", steps}, b.dir + "/plant.out");
  b.rt = Spawn({SVOC_RT_BIN, "-q", "-s", scenario, "--steps", steps}, b.dir + "/rt.out");
  return b;
}

// The one-cycle P of every sample of inverter k's log and its P* (each the three phases' sum).
struct InverterPower {
  std::vector<double> p_w, p_target_w;
};
InverterPower PowerOf(const std::string& log, const std::string& channel, const sim::Scenario& sc, const Params& p) {
  InverterPower r;
  sim::MetricsAccumulator acc(sc, p.cp.ts_s, p.cp.f_n_hz, p.cp.v_n_rms);
  for (const auto& t : ReadTelemetry(log, channel)) {
    acc.Add(static_cast<double>(t.sample) * p.cp.ts_s, {t.v_pcc_v[0], t.v_pcc_v[1], t.v_pcc_v[2]},
            {t.i_inv_a[0], t.i_inv_a[1], t.i_inv_a[2]}, t.freq_hz, {t.p_target_w[0], t.p_target_w[1], t.p_target_w[2]});
    r.p_target_w.push_back(t.p_target_w[0] + t.p_target_w[1] + t.p_target_w[2]);
  }
  for (const control::Abc& ph : acc.p_w()) r.p_w.push_back(ph[0] + ph[1] + ph[2]);
  return r;
}

// Two grid-connected inverters at P* = 200 W each; `svoc-fault setpoint --inverter 2 --p 400W`
// reaches inverter 2's svoc-rt only (SVOC_SETPOINT_2, signed with its key, acknowledged by it): its
// P* steps to 400 W and its P follows; inverter 1's P* never moves and its P stays at 200 W (the
// stiff grid takes the difference).
TEST(HilMicrogrid, ASetpointToInverterTwoChangesInverterTwosPowerAndNotInverterOnes) {
  const std::string dir = TmpDir("mgsp");
  const std::string path = dir + "/two_grid_connected.toml";
  std::ofstream(path) << "name = \"two_grid_connected\"\n"
                         "description = \"two inverters at 200 W, grid connected\"\n"
                         "duration_s = 10.0\n"
                         "[load]\nr_ohm = 25.0\nl_h = 2e-3\n"
                         "[initial]\np_total_w = 0.0\n"
                         "[microgrid]\nbus_c_f = 10e-6\n"
                         "[[microgrid.inverter]]\nrating_va = 1000.0\nline_r_ohm = 0.1\nline_l_h = 1e-3\np_total_w = 200.0\n"
                         "[[microgrid.inverter]]\nrating_va = 1000.0\nline_r_ohm = 0.1\nline_l_h = 1e-3\np_total_w = 200.0\n";
  UseTestKey(dir);
  const std::string k1 = NewKey(dir, "inverter_1.key"), k2 = NewKey(dir, "inverter_2.key");
  const std::string steps = "40000";  // 2 s of plant time
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", path, "--steps", steps, "--inverter-key", "1=" + k1, "--inverter-key",
                       "2=" + k2},
                      dir + "/plant.out");
  std::vector<Child> rts;
  for (int k = 1; k <= 2; ++k) {
    const std::string n = std::to_string(k);
    rts.push_back(Spawn({SVOC_RT_BIN, "-q", "-s", path, "--steps", steps, "--inverter", n, "--key-file", k == 1 ? k1 : k2,
                         "--log", dir + "/rt_" + n + ".lcmlog"},
                        dir + "/rt_" + n + ".out"));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  std::string out;
  const int rc = Fault(dir, {"setpoint", "--inverter", "2", "--key-file", k2, "--p", "400W"}, &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("setpoint acknowledged by svoc-rt of inverter 2 (SVOC_SETPOINT_2) at sample"), std::string::npos) << out;
  for (const Child& c : rts) EXPECT_EQ(Wait(c), 0) << Slurp(c.log);
  ASSERT_EQ(Wait(plant), 0) << Slurp(plant.log);

  const Params p = Load();
  const sim::Scenario sc = sim::LoadScenario(path);
  const InverterPower inv1 = PowerOf(dir + "/rt_1.lcmlog", io::lcm_channels::ChannelsOf(1, 2).telemetry_full, sc, p);
  const InverterPower inv2 = PowerOf(dir + "/rt_2.lcmlog", io::lcm_channels::ChannelsOf(2, 2).telemetry_full, sc, p);
  const std::size_t n = 40000;
  ASSERT_EQ(inv1.p_target_w.size(), n);
  ASSERT_EQ(inv2.p_target_w.size(), n);
  std::size_t step = n;
  for (std::size_t s = 0; s < n; ++s) {
    EXPECT_NEAR(inv1.p_target_w[s], 200.0, 1e-9) << "inverter 1's P* moved at sample " << s;
    if (step == n && inv2.p_target_w[s] > 300.0) step = s;
  }
  ASSERT_LT(step, n) << "inverter 2's P* never changed";
  EXPECT_NEAR(inv2.p_target_w[step - 1], 200.0, 1e-9);
  EXPECT_NEAR(inv2.p_target_w[n - 1], 400.0, 1e-9);
  std::printf("setpoint applied at sample %zu; last cycle: P1 = %.1f W, P2 = %.1f W\n", step, inv1.p_w[n - 1], inv2.p_w[n - 1]);
  ASSERT_LT(step, n - 8000) << "the setpoint came too late in the run to judge the response";
  // Tracking in steady state: within 5 % of the 1 kVA rating (the S-VOC's grid-connected P tracking).
  EXPECT_NEAR(inv2.p_w[n - 1], 400.0, 50.0);
  EXPECT_NEAR(inv1.p_w[n - 1], 200.0, 50.0);
  EXPECT_NEAR(inv1.p_w[step - 1], 200.0, 50.0);
  std::filesystem::remove_all(dir);
}

// Ratings 2:1, grid connected at 100 W each. `svoc-fault setpoint --inverter 2 --p 600W` without the
// scenario: 200 W per phase fits the table's 1000 VA (333.3 VA per phase), so it is sent, and inverter
// 2's svoc-rt, built for its 500 VA, refuses it (200 > 166.7 VA): svoc-fault reports the refused
// acknowledgement (REJECTED, over its rating, the values) and exits 1; inverter 2's P* never moves and
// the run ends normally. With the scenario (--scenario) the same setpoint is refused before sending (exit 2).
TEST(HilMicrogrid, ASetpointOverInverterTwosOwnRatingIsRefusedByItsSvocRtAndReportedAsRejected) {
  const std::string dir = TmpDir("mgsprej");
  const std::string path = dir + "/two_ratings_grid_connected.toml";
  std::ofstream(path) << "name = \"two_ratings_grid_connected\"\n"
                         "description = \"1000 VA and 500 VA at 100 W each, grid connected\"\n"
                         "duration_s = 10.0\n"
                         "[load]\nr_ohm = 25.0\nl_h = 2e-3\n"
                         "[initial]\np_total_w = 0.0\n"
                         "[microgrid]\nbus_c_f = 10e-6\n"
                         "[[microgrid.inverter]]\nrating_va = 1000.0\nline_r_ohm = 0.1\nline_l_h = 1e-3\np_total_w = 100.0\n"
                         "[[microgrid.inverter]]\nrating_va = 500.0\nline_r_ohm = 0.1\nline_l_h = 1e-3\np_total_w = 100.0\n";
  UseTestKey(dir);
  const std::string k1 = NewKey(dir, "inverter_1.key"), k2 = NewKey(dir, "inverter_2.key");
  std::string out;
  EXPECT_EQ(Fault(dir, {"setpoint", "--inverter", "2", "--key-file", k2, "--scenario", path, "--p", "600W"}, &out), 2) << out;
  EXPECT_NE(out.find("microgrid.inverter[1].rating_va (inverter 2)"), std::string::npos) << out;
  const std::string steps = "40000";  // 2 s of plant time
  Child plant = Spawn({SVOC_PLANT_BIN, "-q", "-s", path, "--steps", steps, "--inverter-key", "1=" + k1, "--inverter-key",
                       "2=" + k2},
                      dir + "/plant.out");
  std::vector<Child> rts;
  for (int k = 1; k <= 2; ++k) {
    const std::string n = std::to_string(k);
    rts.push_back(Spawn({SVOC_RT_BIN, "-q", "-s", path, "--steps", steps, "--inverter", n, "--key-file", k == 1 ? k1 : k2,
                         "--log", dir + "/rt_" + n + ".lcmlog"},
                        dir + "/rt_" + n + ".out"));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const int rc = Fault(dir, {"setpoint", "--inverter", "2", "--key-file", k2, "--p", "600W"}, &out);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("svoc-rt of inverter 2 (SVOC_SETPOINT_2) REJECTED the setpoint"), std::string::npos) << out;
  EXPECT_NE(out.find("error 2, over its rating: phase a |S| = 200.0 VA > 166.7 VA"), std::string::npos) << out;
  EXPECT_EQ(out.find("setpoint acknowledged"), std::string::npos) << out;
  for (const Child& c : rts) EXPECT_EQ(Wait(c), 0) << Slurp(c.log);
  ASSERT_EQ(Wait(plant), 0) << Slurp(plant.log);

  const Params p = Load();
  const sim::Scenario sc = sim::LoadScenario(path);
  const InverterPower inv2 = PowerOf(dir + "/rt_2.lcmlog", io::lcm_channels::ChannelsOf(2, 2).telemetry_full, sc, p);
  ASSERT_EQ(inv2.p_target_w.size(), 40000u);
  for (std::size_t s = 0; s < inv2.p_target_w.size(); ++s) {
    ASSERT_NEAR(inv2.p_target_w[s], 100.0, 1e-9) << "inverter 2's P* moved at sample " << s;
  }
  std::filesystem::remove_all(dir);
}

// island, then reconnect 2 cycles later (plant time): the island carries its own load, so the two
// sides stay within the windows and the reconnection closes the breaker; both acknowledged.
TEST(HilMicrogrid, IslandAndReconnectFromSvocFaultAreSignedAppliedAndAcknowledged) {
  const std::string path = kRoot + "/scenarios/hil/microgrid_breaker.toml";
  BreakerRun b = StartBreakerRun(path, "mgbrk", "40000");
  std::string out;
  const int rc_island = Fault(b.dir, {"island", "--at", "+0.5s"}, &out);
  EXPECT_EQ(rc_island, 0) << out;
  EXPECT_NE(out.find("island acknowledged by svoc-plant"), std::string::npos) << out;
  EXPECT_NE(out.find("breaker open"), std::string::npos) << out;
  const int rc_re = Fault(b.dir, {"reconnect", "--at", "+40ms"}, &out);
  EXPECT_EQ(rc_re, 0) << out;
  EXPECT_NE(out.find("reconnect acknowledged by svoc-plant"), std::string::npos) << out;
  EXPECT_NE(out.find("closed after resynchronisation: sync check"), std::string::npos) << out;
  EXPECT_NE(out.find("breaker closed"), std::string::npos) << out;
  EXPECT_EQ(Wait(b.rt), 0) << Slurp(b.rt.log);
  EXPECT_EQ(Wait(b.plant), 0) << Slurp(b.plant.log);
  const std::string plant_out = Slurp(b.plant.log);
  EXPECT_NE(plant_out.find("grid_events=2 rejected=0"), std::string::npos) << plant_out;
  std::filesystem::remove_all(b.dir);
}

// Without the run's key: svoc-fault sends nothing without a key (require_auth); signed with another
// key, the plant rejects the island (bad MAC, error 5), the breaker stays as it was.
TEST(HilMicrogrid, IslandWithoutTheKeyIsRefusedAndChangesNothing) {
  const std::string path = kRoot + "/scenarios/hil/microgrid_breaker.toml";
  BreakerRun b = StartBreakerRun(path, "mgkey", "30000");
  std::string out;
  EXPECT_EQ(Fault(b.dir, {"island", "--key-file", b.dir + "/no_such.key"}, &out), 2) << out;
  EXPECT_NE(out.find("nothing sent"), std::string::npos) << out;
  const std::string other = b.dir + "/other.key";
  std::string kg;
  ASSERT_EQ(Fault(b.dir, {"keygen", other}, &kg), 0) << kg;
  EXPECT_EQ(Fault(b.dir, {"island", "--key-file", other}, &out), 1) << out;
  EXPECT_NE(out.find("REFUSED the island"), std::string::npos) << out;
  EXPECT_NE(out.find("bad MAC"), std::string::npos) << out;
  EXPECT_EQ(Wait(b.rt), 0) << Slurp(b.rt.log);
  EXPECT_EQ(Wait(b.plant), 0) << Slurp(b.plant.log);
  const std::string plant_out = Slurp(b.plant.log);
  EXPECT_NE(plant_out.find("grid_events=0"), std::string::npos) << plant_out;
  // The forged island is the one grid event rejected. auth_rejected counts every rejected signed
  // message, so it may also hold an svoc-rt status signed before svoc-plant's receiver started (refused
  // as stale by design): count the grid-event rejections themselves.
  std::size_t grid_rejections = 0;
  for (auto at = plant_out.find("grid event on SVOC_GRID_EVENT REJECTED: bad mac"); at != std::string::npos;
       at = plant_out.find("grid event on SVOC_GRID_EVENT REJECTED", at + 1))
    ++grid_rejections;
  EXPECT_EQ(grid_rejections, 1u) << plant_out;
  const auto ar = plant_out.find("auth_rejected=");
  ASSERT_NE(ar, std::string::npos) << plant_out;
  EXPECT_GE(std::stoi(plant_out.substr(ar + 14)), 1) << plant_out;
  std::filesystem::remove_all(b.dir);
}

// grid_loss_reconnect: the grid is lost at 0.5 s with 300 W of export surplus; the island's frequency
// leaves the grid's, and a reconnection at 1.2 s (before the scenario's own resynchronisation) is
// refused with the reason (which window fails), on svoc-fault's stderr and the plant's; the breaker
// stays open.
// The island after a grid loss at 600 W export (grid_loss_reconnect.toml) with the operator's
// reconnection timeout cut to 0.1 s: the inverter cannot resynchronise that fast, so the relay refuses
// the reconnect at the timeout, with the reading that kept it open, and the breaker stays open.
TEST(HilMicrogrid, ReconnectIsRefusedWithTheReasonWhileOutOfSync) {
  const std::string dir0 = TmpDir("mgsync_sc");
  const std::string path = dir0 + "/grid_loss_short_timeout.toml";
  {
    std::string text = Slurp(kRoot + "/scenarios/microgrid/grid_loss_reconnect.toml");
    const std::string head = "[microgrid.sync_check]";
    const std::size_t at = text.find(head);
    ASSERT_NE(at, std::string::npos);
    const std::size_t eol = text.find('\n', at);
    text.insert(eol + 1, "operator_timeout_s = 0.1\n");
    std::ofstream(path) << text;
  }
  BreakerRun b = StartBreakerRun(path, "mgsync", "30000");
  std::string out;
  const int rc = Fault(b.dir, {"reconnect", "--at", "+1.2s"}, &out);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("REFUSED the reconnect"), std::string::npos) << out;
  EXPECT_NE(out.find("refused: not in sync within 0.1 s: sync check:"), std::string::npos) << out;
  EXPECT_TRUE(out.find("Hz > 0.100 Hz") != std::string::npos || out.find("deg > 10.0 deg") != std::string::npos ||
              out.find("% > 5.0 %") != std::string::npos)
      << out;
  EXPECT_EQ(Wait(b.rt), 0) << Slurp(b.rt.log);
  EXPECT_EQ(Wait(b.plant), 0) << Slurp(b.plant.log);
  const std::string plant_out = Slurp(b.plant.log);
  EXPECT_NE(plant_out.find("reconnect seq"), std::string::npos) << plant_out;
  EXPECT_NE(plant_out.find("refused: not in sync"), std::string::npos) << plant_out;
  std::filesystem::remove_all(b.dir);
  std::filesystem::remove_all(dir0);
}

// A drifted island (600 W export: its P-f droop holds it below 50 Hz, well outside the 0.1 Hz window)
// and nothing in the scenario closes the breaker: the operator's reconnect asks the inverter to
// resynchronise, the relay closes once the windows have held, and nothing trips.
TEST(HilMicrogrid, AnOperatorReconnectOfADriftedIslandResynchronisesAndCloses) {
  const std::string path = kRoot + "/scenarios/hil/microgrid_island_reconnect.toml";
  BreakerRun b = StartBreakerRun(path, "mgresync", "140000");
  std::string out;
  const int rc = Fault(b.dir, {"reconnect", "--at", "+1.5s"}, &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("reconnect acknowledged by svoc-plant"), std::string::npos) << out;
  EXPECT_NE(out.find("closed after resynchronisation: sync check"), std::string::npos) << out;
  EXPECT_NE(out.find("breaker closed"), std::string::npos) << out;
  EXPECT_EQ(Wait(b.rt), 0) << Slurp(b.rt.log);
  EXPECT_EQ(Wait(b.plant), 0) << Slurp(b.plant.log);
  const std::string plant_out = Slurp(b.plant.log);
  EXPECT_NE(plant_out.find("the inverters resynchronise"), std::string::npos) << plant_out;
  EXPECT_NE(plant_out.find("grid_events=1 rejected=0"), std::string::npos) << plant_out;
  EXPECT_NE(plant_out.find("oc_trips=0"), std::string::npos) << plant_out;
  std::filesystem::remove_all(b.dir);
}

}  // namespace
}  // namespace svoc::test
