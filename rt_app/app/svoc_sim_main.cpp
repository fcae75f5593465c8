// svoc-sim: the offline simulator. Runs a scenario with a chosen controller and the virtual plant in
// one process, lock-step at Ts, and writes timeseries.csv, metrics.json (and, with --plots, PNGs).
//
//   svoc-sim --scenario scenarios/paper/fig11_fault_a_0p1.toml --controller svoc --out out/fig11
//   svoc-sim --scenario FILE --check            (validate the scenario and config, run nothing)
// Exit codes (sim::kExit*): 0 every run completed and passed its acceptance; 3 ran, but a verdict failed
// or the controller tripped unexpectedly (one line per failure on stderr); 1 a run could not complete
// (plant / solver error, a result file could not be written); 2 bad arguments / config / scenario /
// output folder (nothing runs); 130 / 143 interrupted (SIGINT / SIGTERM: the run's outputs so far are
// written, marked "interrupted" in metrics.json).
// Each scenario's outputs are one set (output/output_set.hpp): written whole, or the folder keeps the
// previous complete set; metrics.json is moved in last.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>

#include "io_drivers/board/split_budget.hpp"
#include "rt_app/app/program_util.hpp"
#include "rt_app/config/data_dir.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/output/stop_signal.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/sim/microgrid_runner.hpp"
#include "rt_app/sim/runner.hpp"

namespace {

using namespace svoc;

// Draws the run's PNGs with scripts/plot_run.py (Debian's python3-matplotlib). Returns success.
bool Plot(const std::string& dir, const std::string& title) {
  return svoc::app::RunProgram(
      {"/usr/bin/python3", svoc::app::DataPath("scripts/plot_run.py"), dir, "--title", title});
}

// The run's messages and failures on stderr (one line each), its summary line on stdout.
void PrintRun(const sim::Scenario& sc, const sim::RunResult& r, const std::string& controller, double ts_s,
              const std::string& dir, bool quiet) {
  for (const auto& m : r.messages) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
  for (const auto& m : sim::FailureLines(r)) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
  if (r.split) {
    const sim::SplitStats& l = *r.split;
    std::printf("%-28s link %s: split (%s), exchange %.1f Hz (20 kHz / %d), D = %d samples (%.0f us), bus load %.1f %%, "
                "%llu exchanges, lost %llu board->host / %llu host->board, %llu stale samples, %llu board trips\n",
                sc.name.c_str(), l.link.c_str(), l.mode.c_str(), l.rate_hz, l.divider, l.delay_samples, l.latency_s * 1e6, l.load * 100.0,
                static_cast<unsigned long long>(l.exchanges), static_cast<unsigned long long>(l.lost_up),
                static_cast<unsigned long long>(l.lost_down), static_cast<unsigned long long>(l.stale_samples),
                static_cast<unsigned long long>(l.board_trips));
  }
  if (quiet) return;
  const char* outcome = !r.completed ? "INCOMPLETE" : (r.ok ? "passed" : "FAILED");
  std::printf("%-28s %-10s %7.3f s simulated in %6.3f s (%5.1fx real time) %s%s%s\n", sc.name.c_str(),
              controller.c_str(), double(r.steps) * ts_s, r.wall_s, r.realtime_factor, outcome,
              dir.empty() ? "" : " -> ", out::Printable(dir).c_str());
}

// A microgrid scenario's run (N controllers, the N-branch plant): metrics.json only (per inverter and
// bus; no time series). Returns the result for the exit code.
sim::MicrogridRunResult RunMicrogridScenario(const sim::Scenario& sc, const control::ControllerParams& cp,
                                             const plant::PlantConfig& pc, const sim::RunOptions& opt,
                                             out::OutputSet* set, const std::string& controller, bool quiet) {
  sim::RunOptions o = opt;
  o.timeseries_csv = set && !opt.timeseries_csv.empty() ? set->Path("timeseries.csv") : "";
  const sim::MicrogridRunResult r = sim::RunMicrogrid(sc, cp, pc, o);
  if (set) {
    sim::WriteMicrogridMetricsJson(set->Path("metrics.json"), sc, opt, r);
    set->Commit();
  }
  for (const auto& m : r.messages) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
  for (const auto& m : r.failures) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
  if (!quiet) {
    const char* outcome = !r.completed ? "INCOMPLETE" : (r.ok ? "passed" : "FAILED");
    std::printf("%-28s %-10s %7.3f s simulated in %6.3f s (%5.1fx real time, %zu inverters) %s%s%s\n", sc.name.c_str(),
                controller.c_str(), double(r.steps) * cp.ts_s, r.wall_s, r.realtime_factor, r.inverters.size(), outcome,
                set ? " -> " : "", set ? out::Printable(set->dir()).c_str() : "");
  }
  return r;
}

// --inverter-timeseries: inverter_K.csv of every inverter of a microgrid scenario (none without -o).
std::vector<std::string> InverterCsvPaths(const sim::Scenario& sc, const out::OutputSet* set) {
  std::vector<std::string> v;
  for (std::size_t k = 1; set && k <= sc.microgrid.inverters.size(); ++k) v.push_back(set->Path("inverter_" + std::to_string(k) + ".csv"));
  return v;
}

// The link model (--link, --link-loss*, --link-seed, --link-hold): none = the per-sample mode.
struct LinkArgs {
  std::string link;  // empty: [split] link of the config (default per-sample)
  double loss = -1.0, loss_up = -1.0, loss_down = -1.0;
  std::uint64_t seed = 1;
  int hold = 0;      // 0: [split] hold_exchanges of the config (default 3)
  std::string mode = "auto";  // where the split's voltage regulator runs
};

void AddLinkOptions(CLI::App& app, LinkArgs* a) {
  app.add_option("--link", a->link, std::string("the link between controller and board: ") + board::kLinkForms +
                 "; can / canfd run the split control (docs/CONTROL_DESIGN.md section 13) at the highest exchange "
                 "rate the bus allows (default: [split] link of the config, per-sample without it)");
  app.add_option("--link-loss", a->loss, "split: probability of losing a frame set in either direction (0..0.5)")
      ->check(CLI::Range(0.0, 0.5));
  app.add_option("--link-loss-up", a->loss_up, "split: the same, board -> host only (0..0.5)")->check(CLI::Range(0.0, 0.5));
  app.add_option("--link-loss-down", a->loss_down, "split: the same, host -> board only (0..0.5)")->check(CLI::Range(0.0, 0.5));
  app.add_option("--link-seed", a->seed, "split: seed of the frame-loss draws")->capture_default_str();
  app.add_option("--link-hold", a->hold, "split: the board holds a reference this many exchanges before it goes stale "
                 "(gates off; default: [split] hold_exchanges of the config, 3 without it)")->check(CLI::Range(1, 100));
  app.add_option("--split-mode", a->mode, "split: where the voltage regulator runs: auto (the link's slow-path delay "
                 "decides, docs/CONTROL_DESIGN.md section 13.9), slow-on-host or regulator-on-board")
      ->check(CLI::IsMember({"auto", "slow-on-host", "regulator-on-board"}))->capture_default_str();
}

// False (the message printed, exit 2) for a bad --link, loss options without a split link, or a split
// link with a microgrid scenario.
bool ResolveLink(const LinkArgs& a, const app::SplitTableConfig& cfg, const std::vector<sim::Scenario>& scs,
                 sim::RunOptions* opt) {
  board::LinkSpec spec;
  std::string err;
  const std::string link = a.link.empty() ? cfg.link : a.link;
  if (!board::ParseLinkSpec(link, &spec, &err)) {
    std::cerr << "svoc-sim: --link " << err << "\n";
    return false;
  }
  const bool lossy = a.loss >= 0.0 || a.loss_up >= 0.0 || a.loss_down >= 0.0;
  if (!spec.split) {
    if (lossy) std::cerr << "svoc-sim: --link-loss*: needs a split link (--link can:... or canfd:...), not per-sample\n";
    return !lossy;
  }
  for (const sim::Scenario& sc : scs) {
    if (!sc.microgrid.present) continue;
    std::cerr << "svoc-sim: --link " << link << ": " << out::Printable(sc.file)
              << " is a microgrid scenario; the split link model runs single-inverter scenarios (--link per-sample there)\n";
    return false;
  }
  sim::SplitLinkOptions so;
  so.link = spec;
  so.loss_up = a.loss_up >= 0.0 ? a.loss_up : std::max(0.0, a.loss);
  so.loss_down = a.loss_down >= 0.0 ? a.loss_down : std::max(0.0, a.loss);
  so.seed = a.seed;
  so.hold_exchanges = a.hold > 0 ? a.hold : cfg.hold_exchanges;
  so.host_allowance_s = cfg.host_allowance_s;
  so.slow_path_budget_s = cfg.slow_path_budget_s;
  so.mode = a.mode == "slow-on-host"         ? sim::SplitLinkOptions::Mode::kSlowOnHost
            : a.mode == "regulator-on-board" ? sim::SplitLinkOptions::Mode::kRegulatorOnBoard
                                             : sim::SplitLinkOptions::Mode::kAuto;
  so.link.bus.max_load = cfg.max_load;
  opt->split = so;
  return true;
}

// The run's controller, plant solver (--solver overrides the config's) and link. False: bad --link.
bool SetRunOptions(const std::string& controller, const std::string& solver, const LinkArgs& link,
                   const std::vector<sim::Scenario>& scs, app::ParameterTable* table, sim::RunOptions* opt) {
  plant::PlantConfig* pc = &table->plant;
  if (!solver.empty()) pc->solver.kind = solver == "exact" ? plant::PlantSolverKind::kExact : plant::PlantSolverKind::kArkode;
  control::ParseControllerKind(controller, &opt->controller);
  opt->solver = pc->solver.kind;
  return ResolveLink(link, table->split, scs, opt);
}

int ExitCode(bool incomplete, bool failed) {
  if (incomplete) return sim::kExitIncomplete;
  return failed ? sim::kExitFailed : sim::kExitOk;
}

// Two scenarios with one name would write one folder: refused, naming both files.
void CheckDistinctNames(const std::vector<sim::Scenario>& scs) {
  std::map<std::string, const sim::Scenario*> seen;
  for (const auto& s : scs) {
    const auto [it, fresh] = seen.emplace(s.name, &s);
    if (!fresh) {
      throw config::ConfigError(out::Printable(s.file) + ": name: \"" + s.name + "\" is also the name of " +
                                out::Printable(it->second->file) + ": each scenario of a run needs its own name "
                                "(it names the output folder)");
    }
  }
}

int Main(int argc, char** argv) {
  CLI::App app{"svoc-sim: offline lock-step simulation of the S-VOC controller and the virtual plant"};
  app.footer("Exit codes: 0 every run completed and passed its [acceptance] (scenarios/README.md); 3 ran, but a\n"
             "verdict failed or the controller tripped and the scenario did not expect it (one line per failure on\n"
             "stderr; metrics.json \"ok\": false); 1 a run could not complete (plant or solver error, a result file\n"
             "not written); 2 bad arguments, config, scenario or output folder (nothing runs); 130 / 143 interrupted.\n" +
             app::DataDirHelp());
  std::vector<std::string> scenarios;
  std::string config_path = app::DataPath("config/svoc.toml");
  std::string controller = "svoc";
  std::string solver;
  std::string out_dir;
  int decimate = 1;
  bool no_timeseries = false, check = false, quiet = false, plots = false, inverter_csv = false;
  LinkArgs link;
  AddLinkOptions(app, &link);
  app.add_option("-s,--scenario", scenarios, "scenario file(s) (TOML, see scenarios/README.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-c,--config", config_path, "parameter table")->check(CLI::ExistingFile)->capture_default_str();
  app.add_option("--controller", controller, "controller")->check(CLI::IsMember(svoc::app::ControllerNames()));
  app.add_option("--solver", solver, "plant integrator (default: [plant] solver of the config)")
      ->check(CLI::IsMember(svoc::app::SolverNames()));
  app.add_option("-o,--out", out_dir, "output folder (one sub-folder per scenario if several)");
  app.add_option("--decimate", decimate, "write every N-th sample to timeseries.csv")
      ->check(CLI::Range(1, 1000));
  app.add_flag("--no-timeseries", no_timeseries, "do not write timeseries.csv");
  app.add_flag("--inverter-timeseries", inverter_csv, "a microgrid scenario: also inverter_K.csv per inverter, in "
               "timeseries.csv's single-inverter format (what svoc-log-report --inverter K writes from a HIL run's log)");
  app.add_flag("--plots", plots, "also draw currents.png, power.png, voltages.png (needs the time series)");
  app.add_flag("--check", check, "validate the config and scenario(s), then exit");
  app.add_flag("-q,--quiet", quiet, "print only the summary line");
  app.add_flag_callback(
      "--list-names",
      [] {
        std::fputs(svoc::app::NamesListing().c_str(), stdout);
        throw CLI::Success();
      },
      "print the controller and solver names (one list per line) and the trip causes (one per line), then exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? sim::kExitOk : sim::kExitBadInput;
  }

  app::ParameterTable table;
  std::vector<sim::Scenario> scs;
  try {
    table = app::LoadParameterTable(config_path);
    for (const auto& s : scenarios) scs.push_back(sim::LoadScenario(s, table.controller));
    if (!out_dir.empty()) CheckDistinctNames(scs);
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-sim: " << out::Printable(e.what()) << "\n";
    return sim::kExitBadInput;
  }
  const control::ControllerParams& cp = table.controller;
  plant::PlantConfig& pc = table.plant;
  if (plots && (out_dir.empty() || no_timeseries)) {
    std::cerr << "svoc-sim: --plots needs --out and the time series (drop --no-timeseries)\n";
    return 2;
  }
  if (check) {
    for (const auto& s : scs) std::printf("ok: %s (%s, %.3f s)\n", out::Printable(s.file).c_str(), s.name.c_str(), s.duration_s);
    return 0;
  }
  sim::RunOptions opt;
  if (!SetRunOptions(controller, solver, link, scs, &table, &opt)) return sim::kExitBadInput;
  opt.csv_decimate = decimate;
  // Every output folder is made (and its staging folder) before anything runs: an unusable -o is
  // bad input (exit 2), not a crash after the run.
  std::vector<std::unique_ptr<out::OutputSet>> sets(scs.size());
  try {
    for (std::size_t i = 0; i < scs.size() && !out_dir.empty(); ++i) {
      const std::string dir = scs.size() > 1 ? out_dir + "/" + scs[i].name : out_dir;
      sets[i] = std::make_unique<out::OutputSet>(
          dir, std::initializer_list<std::string_view>{"timeseries.csv", "metrics.json", "currents.png", "power.png", "voltages.png",
                                                       "inverter_1.csv", "inverter_2.csv", "inverter_3.csv", "inverter_4.csv"},
          "metrics.json");
      for (const auto& d : sets[i]->removed_stale()) {
        std::fprintf(stderr, "svoc-sim: removed %s: the staging folder of a run that was killed\n", out::Printable(d).c_str());
      }
    }
  } catch (const out::FolderError& e) {
    std::cerr << "svoc-sim: -o: " << e.what() << "\n";
    return 2;
  }
  sim::InstallStopSignals();
  opt.stop = &sim::StopSignal();
  bool incomplete = false, failed = false;
  double sim_total = 0, wall_total = 0;
  for (std::size_t i = 0; i < scs.size(); ++i) {
    const sim::Scenario& sc = scs[i];
    out::OutputSet* set = sets[i].get();
    const std::string dir = set ? set->dir() : "";
    opt.timeseries_csv = (set && !no_timeseries) ? set->Path("timeseries.csv") : "";
    opt.inverter_csv = inverter_csv ? InverterCsvPaths(sc, set) : std::vector<std::string>{};
    try {
      if (sc.microgrid.present) {
        const sim::MicrogridRunResult r = RunMicrogridScenario(sc, cp, pc, opt, set, controller, quiet);
        sim_total += static_cast<double>(r.steps) * cp.ts_s;
        wall_total += r.wall_s;
        if (r.interrupted_by) return 128 + r.interrupted_by;
        incomplete |= !r.completed;
        failed |= !r.ok;
        continue;
      }
      const sim::RunResult r = sim::RunScenario(sc, cp, pc.params, opt);
      if (set) sim::WriteMetricsJson(set->Path("metrics.json"), sc, opt, r);
      sim_total += static_cast<double>(r.steps) * cp.ts_s;
      wall_total += r.wall_s;
      PrintRun(sc, r, controller, cp.ts_s, dir, quiet);
      if (plots && !opt.timeseries_csv.empty() && !r.interrupted_by &&
          !Plot(set->staging(), sc.name + " (" + controller + ")")) {
        std::fprintf(stderr, "svoc-sim: %s: plotting failed (scripts/plot_run.py)\n", sc.name.c_str());
        incomplete = true;
      }
      if (set) set->Commit();
      if (r.interrupted_by) {
        std::fprintf(stderr, "svoc-sim: %s: interrupted by %s: %s holds the run up to there, marked \"interrupted\" "
                     "in metrics.json; the scenarios after it did not run\n", sc.name.c_str(),
                     sim::SignalName(r.interrupted_by), dir.empty() ? "(no -o)" : out::Printable(dir).c_str());
        return 128 + r.interrupted_by;
      }
      incomplete = incomplete || !r.completed;
      failed = failed || !r.ok;
    } catch (const config::ConfigError& e) {
      std::cerr << "svoc-sim: " << out::Printable(e.what()) << "\n";
      return sim::kExitBadInput;
    } catch (const out::WriteError& e) {
      std::cerr << "svoc-sim: " << sc.name << ": the results could not be written, nothing was kept: "
                << (set ? set->Unstaged(e.what()) : std::string(e.what())) << "\n";
      return sim::kExitIncomplete;
    }
  }
  std::printf("total: %.3f s simulated in %.3f s wall: %.1fx real time (%s, %s)\n", sim_total,
              wall_total, wall_total > 0 ? sim_total / wall_total : 0.0, controller.c_str(),
              opt.solver == plant::PlantSolverKind::kExact ? "exact" : "arkode");
  return ExitCode(incomplete, failed);
}

}  // namespace

int main(int argc, char** argv) { return svoc::out::RunGuarded("svoc-sim", Main, argc, argv); }
