// svoc-envelope, svoc-sim, svoc-log-report and svoc-rt as processes (label `integration`): exit codes,
// outputs and reproducers, on cases whose verdicts are known whatever the controller does (a limit no
// controller can meet, limits every run meets, a trip provoked through the parameter table, bad
// matrix files). Envelope.CiMatrixPassesForSvoc (also label `integration`) asserts that the svoc
// controller passes every case of the reduced matrix.
#include <gtest/gtest.h>

#include <lcm/eventlog.h>

#include <cmath>
#include <cstring>
#include <set>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>

#include "tests/support/hil_test_util.hpp"

namespace svoc::test {
namespace {

using nlohmann::json;

const std::string kSrc = SVOC_SOURCE_DIR;

struct Result {
  int rc = -1;
  std::string out;
};

Result Exec(const std::vector<std::string>& argv, const std::string& dir, const std::string& tag) {
  const Child c = Spawn(argv, dir + "/" + tag + ".out");
  Result r;
  r.rc = Wait(c);
  r.out = Slurp(dir + "/" + tag + ".out");
  return r;
}

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

json ReadJson(const std::string& path) {
  std::ifstream f(path);
  return json::parse(f);
}

// The shipped parameter table with one [controller.protection] value changed, to provoke a trip
// whatever the control law does: v_pcc_max_pu = 1.05 trips "PCC overvoltage" one cycle into a grid
// swell to 1.2 pu (the inverter's whole reactive current through the 2 mH grid inductance moves the
// PCC by < 0.1 pu); vdc_min_v = 210 V trips "dc-link undervoltage" at once on the 200 V dc link.
std::string ConfigWith(const std::string& dir, const std::string& key, double value) {
  std::string text = Slurp(kSrc + "/config/svoc.toml");
  const auto p = text.find(key + " = ");
  EXPECT_NE(p, std::string::npos) << key;
  text.replace(p, text.find(' ', p + key.size() + 3) - p, key + " = " + std::to_string(value));
  const std::string path = dir + "/svoc.toml";
  Write(path, text);
  return path;
}

// Two short setpoint-step cases (0.8 s each): one criterion no run can meet (one-cycle rms <= 0.01 A
// with 200 W flowing), one every run meets (<= 1000 A), the trip rule reported only.
const std::string kKnownMatrix = R"(name = "known"
[defaults]
settle_s = 0.3
[acceptance.impossible]
check = "i_rms_max"
during = "pre"
limit_a = 0.01
families = ["fails"]
[acceptance.loose]
check = "i_rms_max"
during = "run"
limit_a = 1000.0
[acceptance.trips]
check = "trip"
report_only = true
[[family]]
name = "fails"
kind = "setpoint_step"
steps = [{ p_total_w = 700.0 }, { p_total_w = 500.0 }]
[[family]]
name = "passes"
kind = "setpoint_step"
steps = [{ p_total_w = 650.0 }]
)";

TEST(Envelope, KnownVerdictsGiveExitOneAndEveryFailingCaseHasAReproducerThatAgrees) {
  const std::string d = TmpDir("env_known");
  Write(d + "/m.toml", kKnownMatrix);
  const Result r = Exec({SVOC_ENVELOPE_BIN, "-m", d + "/m.toml", "-o", d + "/out", "-j", "2", "--no-plots", "-q"}, d, "env");
  ASSERT_EQ(r.rc, 1) << r.out;
  const json res = ReadJson(d + "/out/results.json");
  EXPECT_EQ(res["counts"]["cases"], 3);
  EXPECT_EQ(res["counts"]["failed"], 2);
  EXPECT_EQ(res["counts"]["passed"], 1);
  const std::string summary = Slurp(d + "/out/summary.md");
  for (const auto& c : res["cases"]) {
    const std::string name = c["name"];
    EXPECT_EQ(c["ok"].get<bool>(), c["family"] == "passes") << name;
    if (c["ok"].get<bool>()) {
      EXPECT_EQ(summary.find("### " + name), std::string::npos);
      continue;
    }
    // The one command in summary.md reproduces the verdict, bit for bit.
    const std::string cmd = c["reproduce"];
    EXPECT_NE(summary.find("### " + name), std::string::npos);
    EXPECT_NE(summary.find(cmd), std::string::npos);
    std::vector<std::string> argv;
    std::istringstream is(cmd);
    for (std::string w; is >> w;) argv.push_back(w);
    argv.insert(argv.end(), {"-o", d + "/" + name, "--no-timeseries", "-q"});
    const Result sim = Exec(argv, d, name);
    EXPECT_EQ(sim.rc, 3) << sim.out;
    EXPECT_NE(sim.out.find("FAIL impossible (i_rms_max) phase a pre"), std::string::npos) << sim.out;
    const json m = ReadJson(d + "/" + name + "/metrics.json");
    EXPECT_FALSE(m["ok"].get<bool>());
    for (const auto& row : res["rows"]) {
      if (row["case"] != name || row["criterion"] != "impossible") continue;
      bool found = false;
      for (const auto& v : m["verdicts"])
        if (v["criterion"] == "impossible" && v["phase"] == row["phase"]) {
          EXPECT_EQ(v["value"].get<double>(), row["value"].get<double>());
          found = true;
        }
      EXPECT_TRUE(found);
    }
  }
  // results.csv: a header and one line per results.json row.
  std::ifstream csv(d + "/out/results.csv");
  std::size_t lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  EXPECT_EQ(lines, res["rows"].size() + 1);
}

TEST(Envelope, AMatrixEveryRunPassesExitsZero) {
  const std::string d = TmpDir("env_pass");
  std::string text = kKnownMatrix;
  text.replace(text.find("limit_a = 0.01"), 14, "limit_a = 100.0");
  Write(d + "/m.toml", text);
  const Result r = Exec({SVOC_ENVELOPE_BIN, "-m", d + "/m.toml", "-o", d + "/out", "--no-plots", "-q"}, d, "env");
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(Slurp(d + "/out/summary.md").find("## Failing cases\n\nNone."), std::string::npos);
}

TEST(Envelope, AProvokedTripFailsTheCasesThatDoNotExpectItWithItsCause) {
  const std::string d = TmpDir("env_trip");
  const std::string cfg = ConfigWith(d, "v_pcc_max_pu", 1.05);
  Write(d + "/m.toml", R"(name = "trip"
[defaults]
settle_s = 0.3
[acceptance.no_trip]
check = "trip"
families = ["plain"]
[acceptance.expected]
check = "trip"
expect = "PCC overvoltage"
families = ["expects_it"]
[[family]]
name = "plain"
kind = "fault"
phases = ["a"]
residual_pu = [1.2]
duration_s = [0.2]
[[family]]
name = "expects_it"
kind = "fault"
phases = ["a"]
residual_pu = [1.2]
duration_s = [0.2]
)");
  const Result r = Exec({SVOC_ENVELOPE_BIN, "-m", d + "/m.toml", "-o", d + "/out", "-c", cfg, "--no-plots", "-q"}, d, "env");
  EXPECT_EQ(r.rc, 1) << r.out;
  const json res = ReadJson(d + "/out/results.json");
  for (const auto& c : res["cases"]) {
    ASSERT_EQ(c["trips"].size(), 1u) << c["name"];
    EXPECT_EQ(c["trips"][0]["cause"], "PCC overvoltage");
    EXPECT_GT(c["trips"][0]["t_s"].get<double>(), 0.5);  // in the swell, not at start-up
    EXPECT_LT(c["trips"][0]["t_s"].get<double>(), 0.6);
    EXPECT_EQ(c["ok"].get<bool>(), c["family"] == "expects_it") << c["name"];
    // The reproducer carries the modified parameter table.
    EXPECT_NE(c["reproduce"].get<std::string>().find("-c " + cfg), std::string::npos);
  }
  EXPECT_NE(Slurp(d + "/out/summary.md").find("TRIP at t = "), std::string::npos);
}

TEST(Envelope, BadMatrixFilesExitTwoNamingFileLineAndKey) {
  const std::string d = TmpDir("env_bad");
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases{
      {"name = \"x\"\n[[family]]\nname = \"f\"\nkind = \"fault\"\nphases = [\"a\"]\nresidual_pu = [0.1]\nduration_s = [0.1]\nspeed = 2\n",
       "m.toml:8:9: family[0].speed: unknown key"},
      {"name = \"x\"\n[[family]]\nname = \"f\"\nkind = \"fault\"\nphases = [\"a\"]\nresidual_pu = [2.0]\nduration_s = [0.1]\n",
       "m.toml:6:15: family[0].residual_pu: element 0 = 2.0 is out of range [0, 1.2] pu"},
      {"name = \"x\"\n[acceptance.s]\ncheck = \"sync\"\nduring = \"frequency\"\nmax_hz = 0.1\n[[family]]\nname = \"f\"\n"
       "kind = \"fault\"\nphases = [\"a\"]\nresidual_pu = [0.1]\nduration_s = [0.1]\n",
       "m.toml:2:1: acceptance.s: the scenario has no frequency event"},
      {"name = \"x\"\n", "family: missing"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    Write(d + "/m.toml", cases[i].text);
    const Result r = Exec({SVOC_ENVELOPE_BIN, "-m", d + "/m.toml", "-o", d + "/out" + std::to_string(i)}, d, "bad");
    EXPECT_EQ(r.rc, 2) << r.out;
    EXPECT_NE(r.out.find(cases[i].expect), std::string::npos) << r.out;
    EXPECT_FALSE(std::filesystem::exists(d + "/out" + std::to_string(i))) << "nothing runs";
  }
  EXPECT_EQ(Exec({SVOC_ENVELOPE_BIN, "-m", d + "/m.toml", "--jobs", "0", "-o", d + "/o"}, d, "args").rc, 2);
}

void CheckCiRun(const std::string& d, const Result& r, const std::string& controller) {
  const json res = ReadJson(d + "/out/results.json");
  const std::size_t n = res["counts"]["cases"];
  EXPECT_EQ(n, res["cases"].size());
  EXPECT_GE(n, 35u);
  EXPECT_EQ(res["controller"], controller);
  std::set<std::string> fams;
  for (const auto& c : res["cases"]) {
    fams.insert(c["family"].get<std::string>());
    EXPECT_TRUE(c["completed"].get<bool>()) << c["name"] << ": " << c["error"];
    EXPECT_TRUE(std::filesystem::exists(c["file"].get<std::string>()));
  }
  EXPECT_EQ(fams.size(), res["families"].size());
  EXPECT_EQ(res["counts"]["passed"].get<std::size_t>() + res["counts"]["failed"].get<std::size_t>(), n);
  const std::string summary = Slurp(d + "/out/summary.md");
  for (const auto& c : res["cases"])
    if (!c["ok"].get<bool>()) {
      EXPECT_NE(summary.find(c["reproduce"].get<std::string>()), std::string::npos) << c["name"];
    }
  EXPECT_EQ(r.rc, res["counts"]["passed"] == n ? 0 : 1) << r.out;
  for (const char* png : {"fault_all.png", "fault_healthy_p.png", "freq_step_table.png", "setpoint_table.png"})
    EXPECT_TRUE(std::filesystem::exists(d + "/out/plots/" + png)) << png;
  EXPECT_NE(r.out.find("cases/s"), std::string::npos);
}

TEST(Envelope, CiMatrixRunsEveryCaseAndWritesEveryOutput) {
  const std::string d = TmpDir("env_ci");
  const Result r = Exec({SVOC_ENVELOPE_BIN, "-m", kSrc + "/scenarios/envelope/ci.toml", "-o", d + "/out",
                         "--controller", "svoc", "-j", "2"}, d, "env");
  CheckCiRun(d, r, "svoc");
}

// The controller's verdicts, not the runner's: every case of the CI matrix passes for svoc (its
// summary.md, with the failing cases' reproducers, is printed if not).
TEST(Envelope, CiMatrixPassesForSvoc) {
  const std::string d = TmpDir("env_ci_svoc");
  const Result r = Exec({SVOC_ENVELOPE_BIN, "-m", kSrc + "/scenarios/envelope/ci.toml", "-o", d + "/out",
                         "--controller", "svoc", "-j", "2", "--no-plots"}, d, "env");
  EXPECT_EQ(r.rc, 0) << Slurp(d + "/out/summary.md");
}

// ---- svoc-sim's exit codes ------------------------------------------------------------------------
const std::string kStep = R"(name = "step"
duration_s = 0.8
[initial]
p_total_w = 600.0
[[setpoint]]
t_s = 0.5
p_total_w = 650.0
)";

TEST(SvocSim, ExitCodesSayWhetherTheRunPassedFailedOrWasRefused) {
  const std::string d = TmpDir("sim_rc");
  Write(d + "/pass.toml", kStep + "[acceptance.loose]\ncheck = \"i_rms_max\"\nduring = \"run\"\nlimit_a = 1000.0\n");
  Write(d + "/fail.toml", kStep + "[acceptance.tight]\ncheck = \"i_rms_max\"\nduring = \"run\"\nlimit_a = 0.01\n");
  Write(d + "/bad.toml", kStep + "[acceptance.tight]\ncheck = \"i_rms_max\"\nduring = \"run\"\nlimit_a = -1.0\n");
  const std::vector<std::string> base{SVOC_SIM_BIN, "--solver", "exact", "--no-timeseries", "-q"};
  auto run = [&](const std::string& f, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> a = base;
    a.insert(a.end(), {"-s", d + "/" + f, "-o", d + "/o_" + f});
    a.insert(a.end(), extra.begin(), extra.end());
    return Exec(a, d, f);
  };
  EXPECT_EQ(run("pass.toml").rc, 0);
  const Result fail = run("fail.toml");
  EXPECT_EQ(fail.rc, 3);
  EXPECT_NE(fail.out.find("step: FAIL tight (i_rms_max) phase a run [0.3, 0.8) s:"), std::string::npos) << fail.out;
  EXPECT_FALSE(ReadJson(d + "/o_fail.toml/metrics.json")["ok"].get<bool>());
  EXPECT_TRUE(ReadJson(d + "/o_fail.toml/metrics.json")["completed"].get<bool>());
  const Result bad = run("bad.toml");
  EXPECT_EQ(bad.rc, 2);
  EXPECT_NE(bad.out.find("bad.toml:11:11: acceptance.tight.limit_a: -1.0 is out of range"), std::string::npos) << bad.out;
  // An unexpected trip (provoked through the table): exit 3, its cause on stderr, ok false.
  const std::string cfg = ConfigWith(d, "vdc_min_v", 210.0);
  const Result trip = run("pass.toml", {"-c", cfg});
  EXPECT_EQ(trip.rc, 3) << trip.out;
  EXPECT_NE(trip.out.find("TRIP at t = "), std::string::npos) << trip.out;
  EXPECT_NE(trip.out.find("dc-link undervoltage trip"), std::string::npos) << trip.out;
  const json m = ReadJson(d + "/o_pass.toml/metrics.json");
  EXPECT_FALSE(m["ok"].get<bool>());
  ASSERT_EQ(m["trips"].size(), 1u);
  EXPECT_EQ(m["trips"][0]["cause"], "dc-link undervoltage");
  EXPECT_DOUBLE_EQ(m["trips"][0]["limit"].get<double>(), 210.0);
}

// ---- svoc-log-report's exit codes, on logs written here ---------------------------------------------
// A log of `seconds` of telemetry at a constant 200 W per phase (50 V, 4 A in phase), optionally with a
// gap in the sequence counter or a latched trip in svoc-rt's status.
void WriteLog(const std::string& path, double seconds, bool gap, bool trip) {
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "w");
  ASSERT_NE(log, nullptr);
  const double ts = 50e-6, w = 2 * 3.14159265358979323846 * 50.0;
  const auto n = static_cast<std::int64_t>(std::llround(seconds / ts));
  svoc_lcm::telemetry_batch_t b{};
  std::int64_t seq = 0, ev = 0;
  auto put = [&](const char* ch, const auto& msg) {
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm_eventlog_event_t e{};
    e.eventnum = ev++;
    e.channellen = static_cast<std::int32_t>(std::strlen(ch));
    e.channel = const_cast<char*>(ch);
    e.datalen = static_cast<std::int32_t>(buf.size());
    e.data = buf.data();
    lcm_eventlog_write_event(log, &e);
  };
  for (std::int64_t k = 0; k < n; ++k) {
    if (gap && k == n / 2) ++seq;
    svoc_lcm::telemetry_t& t = b.samples[b.count++];
    t = {};
    t.seq = seq++;
    t.sample = k;
    t.t_s = static_cast<double>(k) * ts;
    for (int x = 0; x < 3; ++x) {
      const double th = w * t.t_s - 2.0943951023931953 * x;
      t.v_pcc_v[x] = std::sqrt(2.0) * 50.0 * std::cos(th);
      t.i_inv_a[x] = std::sqrt(2.0) * 4.0 * std::cos(th);
      t.p_target_w[x] = 200.0;
    }
    t.freq_hz = 50.0;
    if (b.count == 20) {
      put("SVOC_TELEM_FULL", b);
      b.count = 0;
    }
  }
  svoc_lcm::status_t st{};
  st.role = 1;
  if (trip) {
    st.trip_cause = 1;
    st.trip_phase = 1;
    st.trip_value = 22.5;
    st.trip_limit = 21.2;
    st.trip_sample = n / 2;
  }
  put("SVOC_STATUS_RT", st);
  lcm_eventlog_destroy(log);
}

TEST(SvocLogReport, ExitCodesSayWhetherTheLoggedRunPassedFailedTrippedOrIsIncomplete) {
  const std::string d = TmpDir("logrep_rc");
  Write(d + "/s.toml", "name = \"s\"\nduration_s = 0.5\n[initial]\np_total_w = 600.0\n"
                       "[acceptance.p]\ncheck = \"p_band\"\nduring = \"run\"\nband_pct = 1.0\n");
  auto run = [&](const std::string& tag, bool gap, bool trip) {
    WriteLog(d + "/" + tag + ".lcmlog", 0.5, gap, trip);
    return Exec({SVOC_LOG_REPORT_BIN, "--log", d + "/" + tag + ".lcmlog", "-s", d + "/s.toml", "-o", d + "/" + tag}, d, tag);
  };
  EXPECT_EQ(run("ok", false, false).rc, 0);
  const Result trip = run("trip", false, true);
  EXPECT_EQ(trip.rc, 3) << trip.out;
  EXPECT_NE(trip.out.find("overcurrent trip: phase b"), std::string::npos) << trip.out;
  const json m = ReadJson(d + "/trip/metrics.json");
  ASSERT_EQ(m["trips"].size(), 1u);
  EXPECT_EQ(m["trips"][0]["cause"], "overcurrent");
  EXPECT_DOUBLE_EQ(m["trips"][0]["t_s"].get<double>(), 0.25);
  EXPECT_EQ(run("gap", true, false).rc, 1);
}

// ---- svoc-rt ends with a latched trip: exit 3 -------------------------------------------------------
TEST(SvocRt, ExitsThreeWhenTheRunEndsWithALatchedTrip) {
  const std::string d = TmpDir("rt_rc");
  const std::string cfg = ConfigWith(d, "vdc_min_v", 210.0);
  const std::string sc = kSrc + "/scenarios/paper/fig09_power_step.toml";
  const Result tripped = Exec({SVOC_RT_BIN, "-q", "-c", cfg, "--frontend", "loopback", "-s", sc, "--steps", "8000",
                               "--no-mlock", "--cpus", "none", "--io-cpus", "none"}, d, "rt");
  EXPECT_EQ(tripped.rc, 3) << tripped.out;
  EXPECT_NE(tripped.out.find("ended TRIPPED: dc-link undervoltage trip"), std::string::npos) << tripped.out;
  const Result fine = Exec({SVOC_RT_BIN, "-q", "--frontend", "loopback", "-s", sc, "--steps", "8000", "--no-mlock",
                            "--cpus", "none", "--io-cpus", "none"}, d, "rt_ok");
  EXPECT_EQ(fine.rc, 0) << fine.out;
}

}  // namespace
}  // namespace svoc::test
