// svoc-plant: the virtual plant as a process on LCM (lock-step or wall clock). See docs/HIL.md.
//
//   scripts/netns.sh svoc-plant --scenario scenarios/paper/fig11_fault_a_0p1.toml
// Exit codes: 0 ran to the end, 1 failed (svoc-rt silent, solver error), 2 bad arguments / config.
#include <CLI/CLI.hpp>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "plant_hil/app/microgrid_node.hpp"
#include "plant_hil/app/plant_node.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/config/data_dir.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/security/auth_config.hpp"

namespace {
using namespace svoc;
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
void OnSignal(int sig) {
  g_signal = sig;
  g_stop = true;
}

// --inverter-key K=FILE (repeatable): inverter K's key, for a microgrid scenario of N >= 2 inverters.
// False with the reason on stderr (the option, K's allowed range, the key file's error).
bool LoadInverterKeys(const std::vector<std::string>& specs, const sim::Scenario& sc,
                      std::vector<std::shared_ptr<const security::Key>>* keys) {
  const int n = static_cast<int>(sc.microgrid.inverters.size());
  for (const std::string& spec : specs) {
    const std::size_t eq = spec.find('=');
    if (n < 2) {
      std::cerr << "svoc-plant: --inverter-key " << spec << ": " << sc.file
                << " is not a microgrid scenario of 2..4 inverters (one inverter uses --key-file)\n";
      return false;
    }
    int k = 0;
    try {
      std::size_t used = 0;
      k = eq == std::string::npos ? 0 : std::stoi(spec.substr(0, eq), &used);
      if (used != eq) k = 0;
    } catch (const std::exception&) {
      k = 0;
    }
    if (k < 1 || k > n || eq + 1 >= spec.size()) {
      std::cerr << "svoc-plant: --inverter-key " << spec << ": give K=FILE with the inverter K in 1.." << n
                << " and its key file\n";
      return false;
    }
    keys->resize(static_cast<std::size_t>(n));
    auto& slot = (*keys)[static_cast<std::size_t>(k - 1)];
    if (slot) {
      std::cerr << "svoc-plant: --inverter-key " << spec << ": inverter " << k << "'s key is given twice\n";
      return false;
    }
    try {
      slot = std::make_shared<const security::Key>(security::LoadKeyFile(security::ExpandHome(spec.substr(eq + 1))));
    } catch (const security::AuthError& e) {
      std::cerr << "svoc-plant: --inverter-key " << spec << ": inverter " << k << ": " << e.what() << "\n";
      return false;
    }
  }
  return true;
}

int Main(int argc, char** argv) {
  CLI::App cli{"svoc-plant: the virtual plant (LCL network, RL load, grid emulator) on LCM"};
  cli.footer(app::DataDirHelp());
  std::string config_path = app::DataPath("config/svoc.toml");
  std::string scenario_path, clock, solver, cpus;
  int priority = -1;
  std::uint64_t steps = 0;
  bool quiet = false;
  std::string key_file;
  std::vector<std::string> inverter_keys;
  cli.add_option("-c,--config", config_path, "parameter table")->check(CLI::ExistingFile)->capture_default_str();
  cli.add_option("-s,--scenario", scenario_path, "scenario (load, grid events, duration)")->required()->check(CLI::ExistingFile);
  cli.add_option("--clock", clock, "default: [hil] plant_clock")->check(CLI::IsMember({"lockstep", "wallclock"}));
  cli.add_option("--solver", solver, "default: [plant] solver")->check(CLI::IsMember({"arkode", "exact"}));
  cli.add_option("--steps", steps, "run N samples instead of the scenario's duration, 1 .. 2^62")
      ->check(CLI::Range(1.0, 4.611686018427388e18));
  cli.add_option("--priority", priority, "SCHED_FIFO priority (0 = none; default [hil] plant_fifo_priority)")->check(CLI::Range(0, 99));
  cli.add_option("--cpus", cpus, "CPU list (default [hil] plant_cpus; \"none\" = no pinning)");
  cli.add_option("--key-file", key_file, "command authentication key (default: $SVOC_KEY_FILE, else [security] key_file; "
                 "`svoc-fault keygen` makes one)");
  cli.add_option("--inverter-key", inverter_keys, "K=FILE: a microgrid scenario's inverter K (1..N) has its own key: "
                 "svoc-plant checks SVOC_STATUS_RT_K and signs SVOC_STATUS_PLANT_K with FILE (repeatable; inverters "
                 "without one use --key-file's key; grid events always use --key-file's)");
  cli.add_flag("-q,--quiet", quiet, "print only the summary");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = cli.exit(e);
    return rc == 0 ? 0 : 2;
  }
  plant::PlantConfig pc;
  app::HilConfig hil;
  sim::Scenario sc;
  security::SecurityConfig sec;
  double period_s = 50e-6;
  try {
    const app::ParameterTable t = app::LoadParameterTable(config_path, {.hil = true, .security = true});
    pc = t.plant;
    hil = t.hil;
    sec = t.security;
    sc = sim::LoadScenario(scenario_path, t.controller);
    period_s = pc.params.ts_s;
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-plant: " << e.what() << "\n";
    return 2;
  }
  plant_app::PlantNodeOptions o;
  o.control_url = hil.control_url;
  o.ops_url = hil.ops_url;
  o.lockstep = (clock.empty() ? hil.plant_clock : clock) == "lockstep";
  o.period_ns = std::llround(period_s * 1e9);
  o.solver = solver.empty() ? pc.solver.kind : (solver == "exact" ? plant::PlantSolverKind::kExact : plant::PlantSolverKind::kArkode);
  o.steps = steps;
  o.retransmit_ms = hil.plant_retransmit_ms;
  o.give_up_s = hil.plant_give_up_s;
  o.fifo_priority = priority >= 0 ? priority : hil.plant_fifo_priority;
  o.cpus = hil.plant_cpus;
  if (!cpus.empty()) {
    if (cpus == "none") {
      o.cpus.clear();
    } else if (!rt::ParseCpuList(cpus, &o.cpus)) {
      std::cerr << "svoc-plant: bad CPU list\n";
      return 2;
    }
  }
  o.quiet = quiet;
  try {
    o.auth = security::LoadAuthSetup(key_file, sec);
  } catch (const security::AuthError& e) {
    std::cerr << "svoc-plant: " << e.what() << "\n";
    return 2;
  }
  if (!LoadInverterKeys(inverter_keys, sc, &o.inverter_keys)) return 2;
  if (!o.auth.require_auth) {
    std::cerr << "svoc-plant: WARNING: [security] require_auth = false: grid events on " << o.control_url
              << " are accepted from anyone on the bus, unauthenticated\n";
  }
  std::cerr << security::LanWarnings("svoc-plant", {{"[hil] control_url", o.control_url}, {"[hil] ops_url", o.ops_url}});
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, OnSignal);
  try {
    const plant_app::PlantSummary s = sc.microgrid.present ? plant_app::RunMicrogridPlantNode(sc, pc, o, &g_stop, &g_signal)
                                                           : plant_app::RunPlantNode(sc, pc.params, o, &g_stop, &g_signal);
    if (s.stop != app::StopCause::kNone) std::printf("svoc-plant: run ended: %s\n", s.DescribeStop().c_str());
    std::printf("svoc-plant: summary steps=%llu wall_s=%.3f steps_per_s=%.0f retransmits=%llu stale_commands=%llu "
                "inverters=%d grid_events=%llu rejected=%llu auth_rejected=%llu cmd_timeouts=%llu commands_rejected=%llu "
                "oc_trips=%llu fragments_dropped=%llu publish_errors=%llu solver=%s degraded=%s%s%s\n",
                (unsigned long long)s.steps, s.wall_s, s.wall_s > 0 ? static_cast<double>(s.steps) / s.wall_s : 0.0,
                (unsigned long long)s.retransmits, (unsigned long long)s.stale_commands, s.inverters,
                (unsigned long long)s.grid_events_applied, (unsigned long long)s.grid_events_rejected,
                (unsigned long long)s.auth.rejected(), (unsigned long long)s.cmd_timeouts,
                (unsigned long long)s.commands_rejected, (unsigned long long)s.oc_trips,
                (unsigned long long)s.fragments_dropped, (unsigned long long)s.publish_errors,
                o.solver == plant::PlantSolverKind::kExact ? "exact" : "arkode", rt::DescribeDegraded(s.degraded).c_str(),
                s.ok ? "" : " error=", s.error.c_str());
    if (!sc.microgrid.present) {
      std::printf("svoc-plant: command latency (measurement published -> its command received) n=%llu p50=%.0f "
                  "p99=%.0f p999=%.0f max=%.1f us\n",
                  (unsigned long long)s.latency.count, s.latency.p50_us, s.latency.p99_us, s.latency.p999_us,
                  s.latency.max_us);
    }
    for (std::size_t k = 0; k < s.inverter_latency.size(); ++k) {  // a microgrid run: per inverter
      const plant_app::CommandLatency& l = s.inverter_latency[k];
      std::printf("svoc-plant: inverter %zu command latency (its measurement published -> its command received) n=%llu "
                  "p50=%.0f p99=%.0f p999=%.0f max=%.1f us\n",
                  k + 1, (unsigned long long)l.count, l.p50_us, l.p99_us, l.p999_us, l.max_us);
    }
    if (!o.lockstep) {
      std::printf("svoc-plant: wall clock: overruns=%llu missed_deadlines=%llu wake-up latency n=%llu p50=%.0f "
                  "p99=%.0f p999=%.0f max=%.1f us\n",
                  (unsigned long long)s.overruns, (unsigned long long)s.missed_deadlines,
                  (unsigned long long)s.wake_latency.count, s.wake_latency.p50_us, s.wake_latency.p99_us,
                  s.wake_latency.p999_us, s.wake_latency.max_us);
    }
    return s.ok ? 0 : 1;
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-plant: " << e.what() << "\n";
    return 2;
  }
}
}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
