// svoc-log-report: turns the full-rate telemetry of a HIL run (an LCM log of SVOC_TELEM_FULL, written
// by `svoc-rt --log` or by lcm-logger) into the same timeseries.csv and metrics.json as svoc-sim, so
// the plots and reports read HIL and offline runs alike. The sequence counters prove whether any
// sample was lost; lost samples are reported (and make the exit code 1). The log is read strictly
// (app/lcm_log_format.hpp): bytes that are not part of a whole event (a torn or corrupt event, a
// truncated end) are counted and reported, and make the exit code 1. The run is judged against the
// scenario's [acceptance] like an svoc-sim run; the controller's trips come from svoc-rt's status
// messages (SVOC_STATUS_RT) in the same log.
//
//   svoc-log-report --log rt.lcmlog --scenario scenarios/paper/fig11_fault_a_0p1.toml -o out/hil/fig11
// Exit codes (sim::kExit*): 0 complete and passed; 3 complete, but a verdict failed or the controller
// tripped unexpectedly (one line per failure on stderr); 1 samples missing or the log damaged, or a
// result file could not be written; 2 bad arguments / unreadable files / unusable output folder;
// 130 / 143 interrupted (SIGINT / SIGTERM; with -o the outputs so far are written, marked "interrupted").
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>

#include "plant_hil/playback/scenario_plant.hpp"
#include "io_drivers/lcm/lcm_channels.hpp"
#include "rt_app/app/lcm_log_format.hpp"
#include "rt_app/app/program_util.hpp"
#include "rt_app/config/data_dir.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/output/stop_signal.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/sim/metrics.hpp"
#include "rt_app/scenario/inverter_controller.hpp"
#include "rt_app/sim/runner.hpp"
#include "rt_app/sim/timeseries.hpp"

namespace {

using namespace svoc;

// Sequence counters of the full-rate samples: a gap is lost samples, a step back a repeat.
struct SeqCheck {
  std::int64_t first = -1, last = -1, lost = 0, samples = 0;
  void Add(std::int64_t q) {
    if (first < 0) first = q;
    if (last >= 0 && q != last + 1) lost += q > last ? q - last - 1 : 1;
    last = q;
    ++samples;
  }
};

// The channels of the inverter the log is of: a microgrid run's inverter k of N > 1 has its own
// (io_drivers/lcm/lcm_channels.hpp: SVOC_TELEM_FULL_k, SVOC_STATUS_RT_k); otherwise the plain names.
io::lcm_channels::InverterChannels& LogChannels() {
  static io::lcm_channels::InverterChannels c;
  return c;
}

bool IsTelemetry(const app::LcmLogEvent& e) { return e.channel == LogChannels().telemetry_full; }

// svoc-rt's own count of the log events it lost, as its status_t in the log says (the latest one
// that made it into the file): a loss before a later event shows here even without a sample gap.
struct WriterLosses {
  std::int64_t dropped = 0;
  void Add(const app::LcmLogEvent& e) {
    if (e.channel != LogChannels().status_rt) return;
    svoc_lcm::status_t st;
    if (st.decode(e.data, 0, e.data_len) >= 0 && st.log_dropped > dropped) dropped = st.log_dropped;
  }
  std::string Describe() const {
    return "svoc-rt's status in the log counts " + std::to_string(dropped) + " log events lost (status_t.log_dropped)";
  }
};

// The controller's latched trips, from svoc-rt's status messages: a new trip_cause is a new trip (0:
// an operator reset cleared it).
struct TripWatch {
  double ts_s = 0.0;
  std::int8_t last = 0;
  std::vector<sim::TripRecord> trips;
  void Add(const app::LcmLogEvent& e) {
    if (e.channel != LogChannels().status_rt) return;
    svoc_lcm::status_t st;
    if (st.decode(e.data, 0, e.data_len) < 0 || st.trip_cause == last) return;
    last = st.trip_cause;
    if (last == 0) return;
    const control::TripInfo ti{static_cast<control::TripCause>(last), st.trip_phase, st.trip_value, st.trip_limit,
                               static_cast<std::uint64_t>(st.trip_sample)};
    trips.push_back(sim::MakeTripRecord(ti, ts_s));
  }
};

int Interrupted(const char* what) {
  const int sig = sim::StopSignal().load();
  std::fprintf(stderr, "svoc-log-report: interrupted by %s: %s\n", sim::SignalName(sig), what);
  return 128 + sig;
}

// Every full-rate sample of the log, in order, to `on_sample`; the log's damage and losses.
struct TelemetryRead {
  app::LcmLogScan scan;
  SeqCheck seq;
  WriterLosses losses;
  TripWatch trips;
  std::int64_t undecodable = 0;
};
TelemetryRead ReadTelemetry(const std::string& log_path, const std::function<void(const svoc_lcm::telemetry_t&)>& on_sample,
                            const std::function<bool()>& stopped, double ts_s = 0.0) {
  TelemetryRead r;
  r.trips.ts_s = ts_s;
  auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
  r.scan = app::ScanLcmLog(log_path, [&](const app::LcmLogEvent& e) {
    r.losses.Add(e);
    r.trips.Add(e);
    if (!IsTelemetry(e)) return;
    if (b->decode(e.data, 0, e.data_len) < 0) {
      ++r.undecodable;
      return;
    }
    for (int i = 0; i < b->count; ++i) {
      r.seq.Add(b->samples[i].seq);
      if (on_sample) on_sample(b->samples[i]);
    }
  }, stopped);
  return r;
}

int CheckOnly(const std::string& log_path, const std::function<bool()>& stopped) {
  const TelemetryRead r = ReadTelemetry(log_path, nullptr, stopped);
  const app::LcmLogScan& scan = r.scan;
  const SeqCheck& seq = r.seq;
  const std::string where = out::Printable(log_path);
  if (!scan.error.empty()) {
    std::fprintf(stderr, "svoc-log-report: %s\n", out::Printable(scan.error).c_str());
    return 2;
  }
  if (stopped()) return Interrupted("the check did not finish");
  std::printf("svoc-log-report: %s: %lld samples (seq %lld..%lld), %lld lost, %lld undecodable; log: %s\n",
              where.c_str(), static_cast<long long>(seq.samples), static_cast<long long>(seq.first),
              static_cast<long long>(seq.last), static_cast<long long>(seq.lost), static_cast<long long>(r.undecodable),
              scan.Describe().c_str());
  if (!scan.whole()) {
    std::fprintf(stderr, "svoc-log-report: %s: the log is damaged: %s\n", where.c_str(), scan.Describe().c_str());
  }
  if (r.losses.dropped > 0) std::fprintf(stderr, "svoc-log-report: %s: %s\n", where.c_str(), r.losses.Describe().c_str());
  return seq.lost == 0 && r.undecodable == 0 && seq.samples > 0 && scan.whole() && r.losses.dropped == 0 ? 0 : 1;
}

// One telemetry sample -> the accumulator (with the grid emulator's frequency as the scenario plays
// it) and the CSV row.
void AddSample(const svoc_lcm::telemetry_t& t, sim::GridReference& grid, sim::MetricsAccumulator& acc,
               sim::TimeseriesWriter& csv) {
  const control::Abc v{t.v_pcc_v[0], t.v_pcc_v[1], t.v_pcc_v[2]};
  const control::Abc iv{t.i_inv_a[0], t.i_inv_a[1], t.i_inv_a[2]};
  const control::Abc pref{t.p_target_w[0], t.p_target_w[1], t.p_target_w[2]};
  const control::Abc qref{t.q_target_var[0], t.q_target_var[1], t.q_target_var[2]};
  acc.Add({t.t_s, v, iv, t.freq_hz, grid.FrequencyHz(t.t_s), pref, qref});
  const auto& cm = acc.meter();
  sim::TimeseriesRow row{t.t_s, v, iv, {t.v_grid_v[0], t.v_grid_v[1], t.v_grid_v[2]}, cm.p_w(),
                         cm.q_var(), cm.i_rms_a(), pref, t.freq_hz,
                         {t.v_ref_re_v[0], t.v_ref_re_v[1], t.v_ref_re_v[2]}, 0, 0, t.estimator,
                         t.gates_enabled != 0};
  for (int x = 0; x < 3; ++x) {
    row.limiting |= int(t.limiting[x]) << x;
    row.faulty |= int(t.faulty[x]) << x;
  }
  csv.Write(row);
}

int Report(const std::string& log_path, const sim::Scenario& sc, const app::ParameterTable& table,
           const std::string& controller, const std::string& label, out::OutputSet& set,
           const std::function<bool()>& stopped) {
  const control::ControllerParams& cp = table.controller;
  sim::RunResult res;
  sim::MetricsAccumulator acc(sc, cp.ts_s, cp.f_n_hz, cp.v_n_rms);
  sim::GridReference grid(sc, table.plant.params.grid_v_rms, table.plant.params.grid_hz);
  sim::TimeseriesWriter csv(set.Path("timeseries.csv"));
  const TelemetryRead r = ReadTelemetry(log_path, [&](const svoc_lcm::telemetry_t& t) {
    AddSample(t, grid, acc, csv);
    ++res.steps;
  }, stopped, cp.ts_s);
  const app::LcmLogScan& scan = r.scan;
  const std::int64_t lost = r.seq.lost;
  if (!scan.error.empty()) {
    std::fprintf(stderr, "svoc-log-report: %s\n", out::Printable(scan.error).c_str());
    return 2;
  }
  csv.Close();
  const auto expected = static_cast<std::uint64_t>(std::llround(sc.duration_s / cp.ts_s));
  if (stopped()) {
    res.interrupted_by = sim::StopSignal().load();
    res.messages.push_back(std::string("interrupted by ") + sim::SignalName(res.interrupted_by) +
                           ": the results cover the log up to there only");
  }
  if (lost > 0) res.messages.push_back(std::to_string(lost) + " samples missing (sequence-counter gaps)");
  if (res.steps < expected) {
    res.messages.push_back("log holds " + std::to_string(res.steps) + " of " + std::to_string(expected) +
                           " samples of the scenario");
  }
  if (r.undecodable > 0) res.messages.push_back(std::to_string(r.undecodable) + " undecodable messages");
  if (!scan.whole()) res.messages.push_back("the log is damaged: " + scan.Describe());
  if (r.losses.dropped > 0) res.messages.push_back(r.losses.Describe());
  res.completed = res.messages.empty();
  res.metrics = acc.Finish();
  res.trips = r.trips.trips;
  sim::JudgeRun(acc, cp, controller, &res);
  sim::RunOptions opt;
  control::ParseControllerKind(controller, &opt.controller);
  opt.label = label;
  sim::WriteMetricsJson(set.Path("metrics.json"), sc, opt, res);
  set.Commit();
  std::printf("svoc-log-report: %s: %llu samples, %lld lost, %s -> %s\n", sc.name.c_str(),
              static_cast<unsigned long long>(res.steps), static_cast<long long>(lost),
              !res.completed ? "INCOMPLETE" : (res.ok ? "passed" : "FAILED"), out::Printable(set.dir()).c_str());
  for (const auto& m : res.messages) std::fprintf(stderr, "svoc-log-report: %s\n", m.c_str());
  for (const auto& m : sim::FailureLines(res)) std::fprintf(stderr, "svoc-log-report: %s: %s\n", sc.name.c_str(), m.c_str());
  if (res.interrupted_by) return 128 + res.interrupted_by;
  return !res.completed ? sim::kExitIncomplete : (res.ok ? sim::kExitOk : sim::kExitFailed);
}

int Main(int argc, char** argv) {
  CLI::App app{"svoc-log-report: timeseries.csv and metrics.json from a HIL run's LCM log"};
  app.footer("Exit codes: 0 the log holds the whole run and it passed the scenario's [acceptance]; 3 complete, but a\n"
             "verdict failed or the controller tripped and the scenario did not expect it (one line per failure on\n"
             "stderr); 1 samples missing, the log damaged, or a result file not written; 2 bad arguments, unreadable\n"
             "files or an unusable output folder; 130 / 143 interrupted.\n" +
             app::DataDirHelp());
  std::string log_path, scenario_path, out_dir, controller = "svoc", label = "hil-lcm";
  std::string config_path = app::DataPath("config/svoc.toml");
  app.add_option("--log", log_path, "LCM log with the SVOC_TELEM_FULL channel")->required()->check(CLI::ExistingFile);
  app.add_option("-s,--scenario", scenario_path, "the scenario that was run (windows, events)")
      ->required()
      ->check(CLI::ExistingFile);
  bool check_only = false;
  app.add_option("-o,--out", out_dir, "output folder (required unless --check-only)");
  app.add_flag("--check-only", check_only, "only count the samples and the sequence-counter gaps (soak logs of many GB); "
               "exit 0 if none is missing");
  app.add_option("-c,--config", config_path, "parameter table")->check(CLI::ExistingFile)->capture_default_str();
  app.add_option("--controller", controller, "controller that ran (for metrics.json)")
      ->check(CLI::IsMember(svoc::app::ControllerNames()));
  app.add_option("--label", label, "run label for metrics.json");
  int inverter = 0;
  app.add_option("--inverter", inverter, "a microgrid scenario: the log is of svoc-rt --inverter K (its rating and "
                 "channels); the single-inverter files of that inverter")
      ->check(CLI::Range(1, io::lcm_channels::kMaxInverters));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (!check_only && out_dir.empty()) {
    std::cerr << "svoc-log-report: --out is required (or --check-only)\n";
    return 2;
  }
  app::ParameterTable table;
  sim::Scenario sc;
  try {
    table = app::LoadParameterTable(config_path);
    sc = sim::LoadScenario(scenario_path, table.controller);
    if (!sc.microgrid.present) {
      sim::RefuseMicrogrid(sc, "svoc-log-report");
      if (inverter != 0) throw config::ConfigError("--inverter: " + sc.file + " is not a microgrid scenario");
    } else {
      const int n = static_cast<int>(sc.microgrid.inverters.size());
      if (inverter == 0 && n == 1) inverter = 1;
      if (inverter < 1 || inverter > n) {
        throw config::ConfigError(sc.file + " has " + std::to_string(n) + " inverters: give --inverter 1.." + std::to_string(n));
      }
      table.controller = sim::ControllerForInverter(table.controller, sc.microgrid.inverters[static_cast<std::size_t>(inverter - 1)]);
      LogChannels() = io::lcm_channels::ChannelsOf(inverter, n);
    }
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-log-report: " << out::Printable(e.what()) << "\n";
    return 2;
  }
  std::unique_ptr<out::OutputSet> set;
  if (!check_only) {
    try {
      set = std::make_unique<out::OutputSet>(out_dir, std::initializer_list<std::string_view>{"timeseries.csv", "metrics.json"},
                                             "metrics.json");
      for (const auto& d : set->removed_stale()) {
        std::cerr << "svoc-log-report: removed " << out::Printable(d) << ": the staging folder of a run that was killed\n";
      }
    } catch (const out::FolderError& e) {
      std::cerr << "svoc-log-report: -o: " << e.what() << "\n";
      return 2;
    }
  }
  sim::InstallStopSignals();
  const auto stopped = [] { return sim::StopSignal().load(std::memory_order_relaxed) != 0; };
  try {
    return check_only ? CheckOnly(log_path, stopped) : Report(log_path, sc, table, controller, label, *set, stopped);
  } catch (const out::WriteError& e) {
    std::cerr << "svoc-log-report: the results could not be written, nothing was kept: "
              << (set ? set->Unstaged(e.what()) : std::string(e.what())) << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) { return svoc::out::RunGuarded("svoc-log-report", Main, argc, argv); }
