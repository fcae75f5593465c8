// svoc-envelope: runs a test matrix (scenarios/README.md, "Test matrices") and judges every case
// against the matrix's [acceptance] criteria, the cases in parallel in forked worker processes
// (app/process_pool.hpp says why processes). Writes the case files, results.csv / results.json /
// summary.md and the heat maps (scripts/envelope_plots.py) into --out.
//
//   svoc-envelope -m scenarios/envelope/default.toml -o out/envelope --controller svoc
// Exit codes: 0 every case completed and passed; 1 a case failed, did not complete, or an output could
// not be written; 2 bad arguments, config or matrix (nothing runs).
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <regex>

#include "io_drivers/board/split_budget.hpp"
#include "rt_app/app/envelope_report.hpp"
#include "rt_app/app/process_pool.hpp"
#include "rt_app/app/program_util.hpp"
#include "rt_app/config/data_dir.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/sim/matrix.hpp"
#include "rt_app/sim/runner.hpp"

namespace {

using namespace svoc;
using Clock = std::chrono::steady_clock;

constexpr int kExitAllPassed = 0, kExitSomeFailed = 1, kExitBadInput = 2;

struct Args {
  std::string matrix, out_dir, config = app::DataPath("config/svoc.toml");
  std::string controller = "svoc", solver = "exact", filter, link;
  std::string split_mode = "auto";
  int jobs = 0;
  double timeout_s = 300.0, reference_s = 0.0;
  bool list = false, check = false, no_plots = false, quiet = false;
};

// Progress on stderr: rewritten in place on a terminal, one line every 10 % otherwise.
class Progress {
 public:
  Progress(std::size_t total, bool quiet) : total_(total), quiet_(quiet), tty_(isatty(2) != 0), t0_(Clock::now()) {}
  void Done(bool failed) {
    ++done_;
    failed_ += failed ? 1 : 0;
    if (quiet_) return;
    const double el = std::chrono::duration<double>(Clock::now() - t0_).count();
    const std::size_t step = std::max<std::size_t>(total_ / 10, 1);
    if (!tty_ && done_ % step != 0 && done_ != total_) return;
    const double rate = el > 0 ? static_cast<double>(done_) / el : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0.0;
    std::fprintf(stderr, "%s[%zu/%zu] %3.0f %%  %.1f cases/s  elapsed %.0f s  ETA %d:%02d  failing %zu%s", tty_ ? "\r" : "",
                 done_, total_, 100.0 * static_cast<double>(done_) / static_cast<double>(total_), rate, el,
                 static_cast<int>(eta) / 60, static_cast<int>(eta) % 60, failed_, tty_ && done_ < total_ ? "   " : "\n");
  }

 private:
  std::size_t total_, done_ = 0, failed_ = 0;
  bool quiet_, tty_;
  Clock::time_point t0_;
};

bool ParseArgs(int argc, char** argv, Args* a, int* rc) {
  CLI::App app{"svoc-envelope: runs a test matrix (faults, frequency excursions, setpoint steps) and judges every case"};
  app.footer("Matrix format, criteria and outputs: scenarios/README.md (\"Test matrices\", \"Acceptance\", \"svoc-envelope\n"
             "outputs\"). Cases run in parallel in forked worker processes (one per case, --jobs at a time).\n"
             "Exit codes: 0 every case completed and passed its criteria; 1 a case failed, did not complete, or an output\n"
             "could not be written; 2 bad arguments, config or matrix (nothing runs).\n" +
             svoc::app::DataDirHelp());
  app.add_option("-m,--matrix", a->matrix, "test matrix (TOML)")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--out", a->out_dir, "output folder (required unless --list / --check)");
  app.add_option("-c,--config", a->config, "parameter table")->check(CLI::ExistingFile)->capture_default_str();
  app.add_option("--controller", a->controller, "controller")->check(CLI::IsMember(svoc::app::ControllerNames()));
  app.add_option("--solver", a->solver, "plant integrator (default exact: the matrix-exponential plant)")
      ->check(CLI::IsMember(svoc::app::SolverNames()));
  app.add_option("-j,--jobs", a->jobs, "worker processes at a time (default: every CPU this process may use)")
      ->check(CLI::Range(1, 256));
  app.add_option("--link", a->link, std::string("the link every case runs over (svoc-sim --link): ") + board::kLinkForms +
                 " (default: [split] link of the config, per-sample without it)");
  app.add_option("--split-mode", a->split_mode, "split: where the voltage regulator runs (svoc-sim --split-mode): "
                 "auto, slow-on-host or regulator-on-board")
      ->check(CLI::IsMember({"auto", "slow-on-host", "regulator-on-board"}))->capture_default_str();
  app.add_option("--filter", a->filter, "run only the cases whose name matches this regular expression");
  app.add_option("--timeout-s", a->timeout_s, "per case, wall clock: a case still running is killed and counted "
                 "as not completed (default 300)")->check(CLI::Range(1.0, 36000.0));
  app.add_option("--reference-s", a->reference_s, "serial wall time of single svoc-sim runs of the same cases "
                 "(scripts/envelope.sh --efficiency measures it): the parallel efficiency is quoted against it")
      ->check(CLI::Range(0.0, 1e7));
  app.add_flag("--list", a->list, "print the cases and exit");
  app.add_flag("--check", a->check, "check the config and the matrix (every case and criterion), write the case "
               "files if --out is given, then exit");
  app.add_flag("--no-plots", a->no_plots, "do not draw the heat maps");
  app.add_flag("-q,--quiet", a->quiet, "no progress line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    *rc = app.exit(e) == 0 ? kExitAllPassed : kExitBadInput;
    return false;
  }
  if (a->out_dir.empty() && !a->list && !a->check) {
    std::cerr << "svoc-envelope: --out is required (or --list / --check)\n";
    *rc = kExitBadInput;
    return false;
  }
  if (a->jobs <= 0) a->jobs = app::AvailableCpus();
  return true;
}

// The svoc-sim next to this program (the reproducer of every case).
std::string SvocSimPath() {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "svoc-sim";
  return (self.parent_path() / "svoc-sim").string();
}

app::CaseOutcome Outcome(app::PoolResult&& r) {
  app::CaseOutcome o;
  o.wall_s = r.wall_s;
  o.error = r.error;
  if (!r.completed) return o;
  try {
    o.metrics = nlohmann::json::parse(r.output);
  } catch (const nlohmann::json::exception& e) {
    o.error = std::string("unreadable result from the worker: ") + e.what();
    return o;
  }
  if (o.metrics.contains("error")) {
    o.error = o.metrics["error"].get<std::string>();
    return o;
  }
  // Keep what the outputs use (the windows and overall metrics stay in the case's own svoc-sim run).
  nlohmann::json kept;
  for (const char* k : {"ok", "completed", "trips", "verdicts", "events", "messages"}) kept[k] = std::move(o.metrics[k]);
  o.metrics = std::move(kept);
  o.received = true;
  o.completed = o.metrics.value("completed", false);
  o.ok = o.metrics.value("ok", false);
  if (!o.completed) {
    for (const auto& m : o.metrics["messages"]) o.error += (o.error.empty() ? "" : "; ") + m.get<std::string>();
  }
  return o;
}

bool Plot(const std::string& dir) {
  return app::RunProgram({"/usr/bin/python3", app::DataPath("scripts/envelope_plots.py"), dir});
}

std::string Today() {
  const std::time_t t = std::time(nullptr);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M", std::localtime(&t));
  return b;
}

// --link (or [split] link): a split link runs every case over the link model (sim::SplitLinkOptions with
// the config's [split] hold, allowance and load; no frame loss).
bool SetLink(Args& a, const app::SplitTableConfig& cfg, sim::RunOptions* opt) {
  board::LinkSpec spec;
  std::string err;
  if (a.link.empty()) a.link = cfg.link;
  if (!board::ParseLinkSpec(a.link, &spec, &err)) {
    std::cerr << "svoc-envelope: --link " << err << "\n";
    return false;
  }
  if (spec.split) {
    sim::SplitLinkOptions so;
    so.link = spec;
    so.link.bus.max_load = cfg.max_load;
    so.hold_exchanges = cfg.hold_exchanges;
    so.host_allowance_s = cfg.host_allowance_s;
    so.slow_path_budget_s = cfg.slow_path_budget_s;
    so.mode = a.split_mode == "slow-on-host"         ? sim::SplitLinkOptions::Mode::kSlowOnHost
              : a.split_mode == "regulator-on-board" ? sim::SplitLinkOptions::Mode::kRegulatorOnBoard
                                                     : sim::SplitLinkOptions::Mode::kAuto;
    opt->split = so;
  }
  return true;
}

int Main(int argc, char** argv) {
  Args a;
  int rc = 0;
  if (!ParseArgs(argc, argv, &a, &rc)) return rc;
  app::ParameterTable cfg;
  sim::Matrix m;
  std::vector<sim::MatrixCase> cases;
  try {
    cfg = app::LoadParameterTable(a.config);
    m = sim::LoadMatrix(a.matrix, {a.out_dir.empty() ? "cases" : a.out_dir + "/cases", cfg.plant.params.grid_hz});
    const std::regex re(a.filter.empty() ? ".*" : a.filter);
    for (auto& c : m.cases) {
      if (!std::regex_search(c.name, re)) continue;
      sim::CheckScenarioFits(c.scenario, cfg.controller);  // what svoc-sim would refuse for this case
      cases.push_back(std::move(c));
    }
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-envelope: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::regex_error& e) {
    std::cerr << "svoc-envelope: --filter: not a regular expression: " << e.what() << "\n";
    return kExitBadInput;
  }
  if (cases.empty()) {
    std::cerr << "svoc-envelope: no case matches --filter \"" << a.filter << "\"\n";
    return kExitBadInput;
  }
  if (a.list) {
    for (const auto& c : cases) std::printf("%-44s %s\n", c.name.c_str(), c.scenario.description.c_str());
  }
  if (!a.out_dir.empty()) {
    try {
      std::filesystem::create_directories(a.out_dir + "/cases");
      for (const auto& c : cases) out::WriteWholeFile(c.file, c.text);
    } catch (const std::exception& e) {
      std::cerr << "svoc-envelope: " << e.what() << "\n";
      return kExitSomeFailed;
    }
  }
  if (a.list || a.check) {
    std::printf("ok: %s: %zu cases in %zu families%s%s\n", a.matrix.c_str(), cases.size(), m.families.size(),
                a.out_dir.empty() ? "" : "; case files in ", a.out_dir.empty() ? "" : (a.out_dir + "/cases").c_str());
    return kExitAllPassed;
  }

  sim::RunOptions opt;
  control::ParseControllerKind(a.controller, &opt.controller);
  opt.solver = a.solver == "exact" ? plant::PlantSolverKind::kExact : plant::PlantSolverKind::kArkode;
  if (!SetLink(a, cfg.split, &opt)) return kExitBadInput;
  std::vector<app::CaseOutcome> out(cases.size());
  Progress progress(cases.size(), a.quiet);
  if (!a.quiet) {
    std::fprintf(stderr, "svoc-envelope: %s: %zu cases, controller %s, %s plant, %d worker processes\n", m.name.c_str(),
                 cases.size(), a.controller.c_str(), a.solver.c_str(), a.jobs);
  }
  const auto t0 = Clock::now();
  app::RunInChildren(
      cases.size(), {a.jobs, a.timeout_s},
      [&](std::size_t i) {
        try {
          const sim::RunResult r = sim::RunScenario(cases[i].scenario, cfg.controller, cfg.plant.params, opt);
          return sim::MetricsJson(cases[i].scenario, opt, r);
        } catch (const config::ConfigError& e) {
          return nlohmann::json{{"error", e.what()}}.dump();
        }
      },
      [&](std::size_t i, app::PoolResult&& r) {
        out[i] = Outcome(std::move(r));
        progress.Done(!out[i].ok);
      });
  app::EnvelopeInfo info;
  info.controller = a.controller;
  info.solver = a.solver;
  info.config = a.config;
  info.out_dir = a.out_dir;
  info.reproduce = SvocSimPath();
  info.reproduce_tail = "--solver " + a.solver + " --controller " + a.controller + (a.link == "per-sample" ? "" : " --link " + a.link);
  if (a.config != app::DataPath("config/svoc.toml")) info.reproduce_tail += " -c " + a.config;
  info.jobs = a.jobs;
  info.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
  info.reference_s = a.reference_s;
  info.created = Today();
  try {
    app::WriteEnvelopeOutputs(m, cases, out, info);
  } catch (const std::exception& e) {
    std::cerr << "svoc-envelope: " << e.what() << "\n";
    return kExitSomeFailed;
  }
  const app::EnvelopeCounts n = app::Count(cases, out);
  bool plots_ok = true;
  if (!a.no_plots && !Plot(a.out_dir)) {
    std::cerr << "svoc-envelope: drawing the heat maps failed (scripts/envelope_plots.py)\n";
    plots_ok = false;
  }
  std::printf("svoc-envelope: %s (%s, %s): %zu cases: %zu passed, %zu failed, %zu did not complete; %.1f s, %.2f cases/s, "
              "%d workers, in-run efficiency %.2f", m.name.c_str(), a.controller.c_str(), a.solver.c_str(), n.cases,
              n.passed, n.failed, n.incomplete, info.elapsed_s, info.elapsed_s > 0 ? double(n.cases) / info.elapsed_s : 0.0,
              info.jobs, info.elapsed_s > 0 ? n.case_s / (info.jobs * info.elapsed_s) : 0.0);
  if (a.reference_s > 0) std::printf(", efficiency vs single svoc-sim runs %.2f", app::Efficiency(n, info));
  std::printf(" -> %s/summary.md\n", a.out_dir.c_str());
  return n.passed == n.cases && plots_ok ? kExitAllPassed : kExitSomeFailed;
}

}  // namespace

int main(int argc, char** argv) { return svoc::out::RunGuarded("svoc-envelope", Main, argc, argv); }
