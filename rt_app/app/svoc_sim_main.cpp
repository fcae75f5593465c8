// svoc-sim: the offline simulator. Runs a scenario with a chosen controller and the virtual plant in
// one process, lock-step at Ts, and writes timeseries.csv, metrics.json (and, with --plots, PNGs).
//
//   svoc-sim --scenario scenarios/paper/fig11_fault_a_0p1.toml --controller svoc --out out/fig11
//   svoc-sim --scenario FILE --check            (validate the scenario and config, run nothing)
// Exit codes (sim::kExit*): 0 every run completed and passed its acceptance; 3 ran, but a verdict failed
// or the controller tripped unexpectedly (one line per failure on stderr); 1 a run could not complete
// (plant / solver error, output not written); 2 bad arguments / config / scenario (nothing runs).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "app/sim_config.hpp"
#include "sim/runner.hpp"

namespace {

using namespace svoc;

// Draws the run's PNGs with scripts/plot_run.py (Debian's python3-matplotlib). Returns success.
bool Plot(const std::string& dir, const std::string& title) {
  return svoc::app::RunProgram(
      {"/usr/bin/python3", std::string(SVOC_SOURCE_DIR) + "/scripts/plot_run.py", dir, "--title", title});
}

int Main(int argc, char** argv) {
  CLI::App app{"svoc-sim: offline lock-step simulation of the S-VOC controller and the virtual plant"};
  app.footer("Exit codes: 0 every run completed and passed its [acceptance] (scenarios/README.md); 3 ran, but a\n"
             "verdict failed or the controller tripped and the scenario did not expect it (one line per failure on\n"
             "stderr; metrics.json \"ok\": false); 1 a run could not complete (plant or solver error, output not\n"
             "written); 2 bad arguments, config or scenario (nothing runs).");
  std::vector<std::string> scenarios;
  std::string config_path = std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml";
  std::string controller = "svoc";
  std::string solver;
  std::string out_dir;
  int decimate = 1;
  bool no_timeseries = false, check = false, quiet = false, plots = false;
  app.add_option("-s,--scenario", scenarios, "scenario file(s) (TOML, see scenarios/README.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("-c,--config", config_path, "parameter table")->check(CLI::ExistingFile);
  app.add_option("--controller", controller, "controller")->check(CLI::IsMember(svoc::app::ControllerNames()));
  app.add_option("--solver", solver, "plant integrator (default: [plant] solver of the config)")
      ->check(CLI::IsMember({"arkode", "exact"}));
  app.add_option("-o,--out", out_dir, "output folder (one sub-folder per scenario if several)");
  app.add_option("--decimate", decimate, "write every N-th sample to timeseries.csv")
      ->check(CLI::Range(1, 1000));
  app.add_flag("--no-timeseries", no_timeseries, "do not write timeseries.csv");
  app.add_flag("--plots", plots, "also draw currents.png, power.png, voltages.png (needs the time series)");
  app.add_flag("--check", check, "validate the config and scenario(s), then exit");
  app.add_flag("-q,--quiet", quiet, "print only the summary line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? sim::kExitOk : sim::kExitBadInput;
  }

  control::ControllerParams cp;
  plant::PlantConfig pc;
  std::vector<sim::Scenario> scs;
  try {
    const svoc::app::SimConfig cfg = svoc::app::LoadSimConfig(config_path);
    cp = cfg.cp;
    pc = cfg.pc;
    for (const auto& s : scenarios) scs.push_back(sim::LoadScenario(s));
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-sim: " << e.what() << "\n";
    return sim::kExitBadInput;
  }
  if (plots && (out_dir.empty() || no_timeseries)) {
    std::cerr << "svoc-sim: --plots needs --out and the time series (drop --no-timeseries)\n";
    return sim::kExitBadInput;
  }
  if (check) {
    for (const auto& s : scs) std::printf("ok: %s (%s, %.3f s)\n", s.file.c_str(), s.name.c_str(), s.duration_s);
    return 0;
  }
  if (!solver.empty()) pc.solver.kind = solver == "exact" ? plant::PlantSolverKind::kExact : plant::PlantSolverKind::kArkode;

  sim::RunOptions opt;
  control::ParseControllerKind(controller, &opt.controller);
  opt.solver = pc.solver.kind;
  opt.csv_decimate = decimate;
  bool incomplete = false, failed = false;
  double sim_total = 0, wall_total = 0;
  for (const auto& sc : scs) {
    std::string dir = out_dir;
    if (!dir.empty() && scs.size() > 1) dir += "/" + sc.name;
    if (!dir.empty()) std::filesystem::create_directories(dir);
    opt.timeseries_csv = (!dir.empty() && !no_timeseries) ? dir + "/timeseries.csv" : "";
    sim::RunResult r;
    try {
      r = sim::RunScenario(sc, cp, pc.params, opt);
    } catch (const config::ConfigError& e) {  // the scenario asks for something the plant cannot do
      std::cerr << "svoc-sim: " << e.what() << "\n";
      return sim::kExitBadInput;
    }
    try {
      if (!dir.empty()) sim::WriteMetricsJson(dir + "/metrics.json", sc, opt, r);
    } catch (const config::ConfigError& e) {  // output not written: the run did not complete its job
      std::cerr << "svoc-sim: " << e.what() << "\n";
      return sim::kExitIncomplete;
    }
    sim_total += static_cast<double>(r.steps) * cp.ts_s;
    wall_total += r.wall_s;
    for (const auto& m : r.messages) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
    for (const auto& m : sim::FailureLines(r)) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
    if (!quiet) {
      std::printf("%-28s %-10s %7.3f s simulated in %6.3f s (%5.1fx real time) %s%s%s\n", sc.name.c_str(),
                  controller.c_str(), double(r.steps) * cp.ts_s, r.wall_s, r.realtime_factor,
                  !r.completed ? "INCOMPLETE" : (r.ok ? "passed" : "FAILED"), dir.empty() ? "" : " -> ", dir.c_str());
    }
    if (plots && !opt.timeseries_csv.empty() && !Plot(dir, sc.name + " (" + controller + ")")) {
      std::fprintf(stderr, "svoc-sim: %s: plotting failed (scripts/plot_run.py)\n", sc.name.c_str());
      incomplete = true;
    }
    incomplete = incomplete || !r.completed;
    failed = failed || !r.ok;
  }
  std::printf("total: %.3f s simulated in %.3f s wall: %.1fx real time (%s, %s)\n", sim_total,
              wall_total, wall_total > 0 ? sim_total / wall_total : 0.0, controller.c_str(),
              opt.solver == plant::PlantSolverKind::kExact ? "exact" : "arkode");
  return incomplete ? sim::kExitIncomplete : (failed ? sim::kExitFailed : sim::kExitOk);
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
