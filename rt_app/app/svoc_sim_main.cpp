// svoc-sim: the offline simulator. Runs a scenario with a chosen controller and the virtual plant in
// one process, lock-step at Ts, and writes timeseries.csv, metrics.json (and, with --plots, PNGs).
//
//   svoc-sim --scenario scenarios/paper/fig11_fault_a_0p1.toml --controller svoc --out out/fig11
//   svoc-sim --scenario FILE --check            (validate the scenario and config, run nothing)
// Exit codes: 0 ok, 1 run failed (plant/solver error), 2 bad arguments / config / scenario.
#include <CLI/CLI.hpp>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "config/controller_config.hpp"
#include "model/plant_config.hpp"
#include "sim/runner.hpp"

extern char** environ;

namespace {

using namespace svoc;

// Draws the run's PNGs with scripts/plot_run.py (Debian's python3-matplotlib). Returns success.
bool Plot(const std::string& dir, const std::string& title) {
  const std::string script = std::string(SVOC_SOURCE_DIR) + "/scripts/plot_run.py";
  std::vector<std::string> args{"/usr/bin/python3", script, dir, "--title", title};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

int Main(int argc, char** argv) {
  CLI::App app{"svoc-sim: offline lock-step simulation of the S-VOC controller and the virtual plant"};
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
  app.add_option("--controller", controller, "controller")
      ->check(CLI::IsMember({"svoc", "svoc-noest", "baseline"}));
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
    return rc == 0 ? 0 : 2;
  }

  control::ControllerParams cp;
  plant::PlantConfig pc;
  std::vector<sim::Scenario> scs;
  try {
    const toml::table root = config::ParseFile(config_path);
    config::TableReader r(root, config_path);
    config::TableReader ct = r.Table("controller");
    cp = config::LoadControllerParams(ct);
    config::TableReader pt = r.Table("plant");
    pc = plant::LoadPlantConfig(pt);
    for (const char* other : {"rt", "hil", "security"}) {  // svoc-rt's and svoc-plant's tables (issues 4, 7)
      if (r.Has(other)) r.Table(other);
    }
    r.Finish();
    for (const auto& s : scenarios) scs.push_back(sim::LoadScenario(s));
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-sim: " << e.what() << "\n";
    return 2;
  }
  if (plots && (out_dir.empty() || no_timeseries)) {
    std::cerr << "svoc-sim: --plots needs --out and the time series (drop --no-timeseries)\n";
    return 2;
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
  int rc = 0;
  double sim_total = 0, wall_total = 0;
  for (const auto& sc : scs) {
    std::string dir = out_dir;
    if (!dir.empty() && scs.size() > 1) dir += "/" + sc.name;
    if (!dir.empty()) std::filesystem::create_directories(dir);
    opt.timeseries_csv = (!dir.empty() && !no_timeseries) ? dir + "/timeseries.csv" : "";
    try {
      const sim::RunResult r = sim::RunScenario(sc, cp, pc.params, opt);
      if (!dir.empty()) sim::WriteMetricsJson(dir + "/metrics.json", sc, opt, r);
      sim_total += static_cast<double>(r.steps) * cp.ts_s;
      wall_total += r.wall_s;
      for (const auto& m : r.messages) std::fprintf(stderr, "svoc-sim: %s: %s\n", sc.name.c_str(), m.c_str());
      if (!quiet) {
        std::printf("%-28s %-10s %7.3f s simulated in %6.3f s (%5.1fx real time)%s%s\n", sc.name.c_str(),
                    controller.c_str(), double(r.steps) * cp.ts_s, r.wall_s, r.realtime_factor,
                    dir.empty() ? "" : " -> ", dir.c_str());
      }
      if (plots && !opt.timeseries_csv.empty() &&
          !Plot(dir, sc.name + " (" + controller + ")")) {
        std::fprintf(stderr, "svoc-sim: %s: plotting failed (scripts/plot_run.py)\n", sc.name.c_str());
        rc = 1;
      }
      if (!r.ok) rc = 1;
    } catch (const config::ConfigError& e) {
      std::cerr << "svoc-sim: " << e.what() << "\n";
      return 2;
    }
  }
  std::printf("total: %.3f s simulated in %.3f s wall: %.1fx real time (%s, %s)\n", sim_total,
              wall_total, wall_total > 0 ? sim_total / wall_total : 0.0, controller.c_str(),
              opt.solver == plant::PlantSolverKind::kExact ? "exact" : "arkode");
  return rc;
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
