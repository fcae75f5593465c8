// svoc-log-report: turns the full-rate telemetry of a HIL run (an LCM log of SVOC_TELEM_FULL, written
// by `svoc-rt --log` or by lcm-logger) into the same timeseries.csv and metrics.json as svoc-sim, so
// the plots and reports read HIL and offline runs alike. The sequence counters prove whether any
// sample was lost; lost samples are reported (and make the exit code 1). The run is judged against
// the scenario's [acceptance] like an svoc-sim run; the controller's trips come from the status
// messages (SVOC_STATUS_RT) svoc-rt --log writes into the same log.
//
//   svoc-log-report --log rt.lcmlog --scenario scenarios/paper/fig11_fault_a_0p1.toml -o out/hil/fig11
// Exit codes (sim::kExit*): 0 complete and passed; 3 complete, but a verdict failed or the controller
// tripped unexpectedly; 1 samples missing from the log (or metrics not written); 2 bad arguments /
// unreadable files.
#include <CLI/CLI.hpp>
#include <lcm/eventlog.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <svoc_lcm/telemetry_batch_t.hpp>

#include <svoc_lcm/status_t.hpp>

#include "config/controller_config.hpp"
#include "model/plant_config.hpp"
#include "sim/metrics.hpp"
#include "sim/runner.hpp"
#include "sim/scenario_player.hpp"
#include "sim/timeseries.hpp"

namespace {

using namespace svoc;

// The run rebuilt from the log: telemetry samples into the metrics and the time series, the
// controller's latched trips from svoc-rt's status messages.
struct Replay {
  Replay(const sim::Scenario& sc, const control::ControllerParams& cp, const plant::PlantParams& pp,
         sim::TimeseriesWriter& out)
      : acc(sc, cp.ts_s, cp.f_n_hz, cp.v_n_rms), grid(sc, pp.grid_v_rms, pp.grid_hz), csv(out), ts(cp.ts_s) {}

  void Status(const lcm_eventlog_event_t& e) {
    if (status->decode(e.data, 0, static_cast<int>(e.datalen)) < 0 || status->trip_cause == last_cause) return;
    last_cause = status->trip_cause;  // a new latched trip (0: cleared by an operator reset)
    if (last_cause == 0) return;
    const control::TripInfo ti{static_cast<control::TripCause>(last_cause), status->trip_phase, status->trip_value,
                               status->trip_limit, static_cast<std::uint64_t>(status->trip_sample)};
    res.trips.push_back(sim::MakeTripRecord(ti, ts));
  }

  void Telemetry(const lcm_eventlog_event_t& e) {
    if (batch->decode(e.data, 0, static_cast<int>(e.datalen)) < 0) {
      ++decode_errors;
      return;
    }
    for (int i = 0; i < batch->count; ++i) Sample(batch->samples[i]);
  }

  void Sample(const svoc_lcm::telemetry_t& t) {
    if (last_seq >= 0 && t.seq != last_seq + 1) lost += t.seq - last_seq - 1;
    last_seq = t.seq;
    const control::Abc v{t.v_pcc_v[0], t.v_pcc_v[1], t.v_pcc_v[2]};
    const control::Abc iv{t.i_inv_a[0], t.i_inv_a[1], t.i_inv_a[2]};
    const control::Abc pref{t.p_target_w[0], t.p_target_w[1], t.p_target_w[2]};
    const control::Abc qref{t.q_target_var[0], t.q_target_var[1], t.q_target_var[2]};
    acc.Add({t.t_s, v, iv, t.freq_hz, grid.FrequencyHz(t.t_s), pref, qref});
    const auto& cm = acc.meter();
    sim::TimeseriesRow row{t.t_s, v, iv, {t.v_grid_v[0], t.v_grid_v[1], t.v_grid_v[2]}, cm.p_w(), cm.q_var(),
                           cm.i_rms_a(), pref, t.freq_hz, {t.v_ref_re_v[0], t.v_ref_re_v[1], t.v_ref_re_v[2]}, 0, 0,
                           t.estimator, t.gates_enabled != 0};
    for (int x = 0; x < 3; ++x) {
      row.limiting |= int(t.limiting[x]) << x;
      row.faulty |= int(t.faulty[x]) << x;
    }
    csv.Write(row);
    ++res.steps;
  }

  sim::RunResult res;
  sim::MetricsAccumulator acc;
  sim::GridReference grid;
  sim::TimeseriesWriter& csv;
  double ts;
  std::int8_t last_cause = 0;
  std::int64_t last_seq = -1, lost = 0, decode_errors = 0;
  std::unique_ptr<svoc_lcm::status_t> status = std::make_unique<svoc_lcm::status_t>();
  std::unique_ptr<svoc_lcm::telemetry_batch_t> batch = std::make_unique<svoc_lcm::telemetry_batch_t>();
};

int Main(int argc, char** argv) {
  CLI::App app{"svoc-log-report: timeseries.csv and metrics.json from a HIL run's LCM log"};
  app.footer("Exit codes: 0 the log holds the whole run and it passed the scenario's [acceptance]; 3 complete, but a\n"
             "verdict failed or the controller tripped and the scenario did not expect it (one line per failure on\n"
             "stderr); 1 samples missing (sequence-counter gaps, short log) or metrics not written; 2 bad arguments\n"
             "or unreadable files.");
  std::string log_path, scenario_path, out_dir, controller = "svoc", label = "hil-lcm";
  std::string config_path = std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml";
  app.add_option("--log", log_path, "LCM log with the SVOC_TELEM_FULL channel")->required()->check(CLI::ExistingFile);
  app.add_option("-s,--scenario", scenario_path, "the scenario that was run (windows, events)")
      ->required()
      ->check(CLI::ExistingFile);
  bool check_only = false;
  app.add_option("-o,--out", out_dir, "output folder (required unless --check-only)");
  app.add_flag("--check-only", check_only, "only count the samples and the sequence-counter gaps (soak logs of many GB); "
               "exit 0 if none is missing");
  app.add_option("-c,--config", config_path, "parameter table")->check(CLI::ExistingFile);
  app.add_option("--controller", controller, "controller that ran (for metrics.json)")
      ->check(CLI::IsMember({"svoc", "svoc-noest", "baseline"}));
  app.add_option("--label", label, "run label for metrics.json");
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
  control::ControllerParams cp;
  plant::PlantParams pp;
  sim::Scenario sc;
  try {
    const toml::table root = config::ParseFile(config_path);
    config::TableReader r(root, config_path);
    config::TableReader ct = r.Table("controller");
    cp = config::LoadControllerParams(ct);
    config::TableReader pt = r.Table("plant");
    pp = plant::LoadPlantConfig(pt).params;
    sc = sim::LoadScenario(scenario_path);
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-log-report: " << e.what() << "\n";
    return 2;
  }
  lcm_eventlog_t* log = lcm_eventlog_create(log_path.c_str(), "r");
  if (!log) {
    std::cerr << "svoc-log-report: " << log_path << ": cannot open as an LCM log\n";
    return 2;
  }
  if (check_only) {
    std::int64_t last = -1, lost = 0, samples = 0, bad = 0, first = -1;
    auto b = std::make_unique<svoc_lcm::telemetry_batch_t>();
    while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
      if (std::string(e->channel, static_cast<std::size_t>(e->channellen)) == "SVOC_TELEM_FULL") {
        if (b->decode(e->data, 0, static_cast<int>(e->datalen)) < 0) {
          ++bad;
        } else {
          for (int i = 0; i < b->count; ++i) {
            const std::int64_t q = b->samples[i].seq;
            if (first < 0) first = q;
            if (last >= 0 && q != last + 1) lost += q > last ? q - last - 1 : 1;
            last = q;
            ++samples;
          }
        }
      }
      lcm_eventlog_free_event(e);
    }
    lcm_eventlog_destroy(log);
    std::printf("svoc-log-report: %s: %lld samples (seq %lld..%lld), %lld lost, %lld undecodable\n", log_path.c_str(),
                static_cast<long long>(samples), static_cast<long long>(first), static_cast<long long>(last),
                static_cast<long long>(lost), static_cast<long long>(bad));
    return lost == 0 && bad == 0 && samples > 0 ? 0 : 1;
  }
  std::filesystem::create_directories(out_dir);
  std::unique_ptr<sim::TimeseriesWriter> csv;
  try {
    csv = std::make_unique<sim::TimeseriesWriter>(out_dir + "/timeseries.csv");
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-log-report: " << e.what() << "\n";
    lcm_eventlog_destroy(log);
    return 2;
  }
  Replay rp(sc, cp, pp, *csv);
  while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
    const std::string ch(e->channel, static_cast<std::size_t>(e->channellen));
    if (ch == "SVOC_STATUS_RT") rp.Status(*e);
    if (ch == "SVOC_TELEM_FULL") rp.Telemetry(*e);
    lcm_eventlog_free_event(e);
  }
  lcm_eventlog_destroy(log);
  csv.reset();
  sim::RunResult& res = rp.res;
  sim::MetricsAccumulator& acc = rp.acc;
  const std::int64_t lost = rp.lost, decode_errors = rp.decode_errors;
  const auto expected = static_cast<std::uint64_t>(std::llround(sc.duration_s / cp.ts_s));
  if (lost > 0) res.messages.push_back(std::to_string(lost) + " samples missing (sequence-counter gaps)");
  if (res.steps < expected) {
    res.messages.push_back("log holds " + std::to_string(res.steps) + " of " + std::to_string(expected) +
                           " samples of the scenario");
  }
  if (decode_errors > 0) res.messages.push_back(std::to_string(decode_errors) + " undecodable messages");
  res.completed = res.messages.empty();
  res.metrics = acc.Finish();
  sim::RunOptions opt;
  control::ParseControllerKind(controller, &opt.controller);
  opt.label = label;
  sim::JudgeRun(acc, cp, controller, &res);
  try {
    sim::WriteMetricsJson(out_dir + "/metrics.json", sc, opt, res);
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-log-report: " << e.what() << "\n";
    return sim::kExitIncomplete;
  }
  std::printf("svoc-log-report: %s: %llu samples, %lld lost, %s -> %s\n", sc.name.c_str(),
              static_cast<unsigned long long>(res.steps), static_cast<long long>(lost),
              !res.completed ? "INCOMPLETE" : (res.ok ? "passed" : "FAILED"), out_dir.c_str());
  for (const auto& m : res.messages) std::fprintf(stderr, "svoc-log-report: %s\n", m.c_str());
  for (const auto& m : sim::FailureLines(res)) std::fprintf(stderr, "svoc-log-report: %s: %s\n", sc.name.c_str(), m.c_str());
  return !res.completed ? sim::kExitIncomplete : (res.ok ? sim::kExitOk : sim::kExitFailed);
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
