// svoc-rt: the real-time controller process. Runs the controller at 20 kHz against a front end
// (the virtual plant over LCM), on the lock-step clock (one step per measurement, HIL on simulated
// time) or the wall clock (absolute deadlines, 50 us). Telemetry, status and run-time setpoints on
// the LCM ops bus. See docs/HIL.md. With --frontend can | serial it drives the gate-driver board (or
// svoc-board-emu) over SocketCAN or a serial line (docs/HIL.md "Board link").
//
//   scripts/netns.sh svoc-rt --scenario scenarios/paper/fig11_fault_a_0p1.toml --clock lockstep
// Exit codes: 0 ok; 3 the run ended with the controller's latched protection trip in force (gates off,
// "ended TRIPPED" on stderr; a trip an operator reset cleared before the end does not count); 1 run
// failed (stalled, refused, plant failed); 2 bad arguments / config.
#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <cstdio>
#include <iostream>

#include "io_drivers/board/bus_budget.hpp"
#include "io_drivers/board/split_budget.hpp"
#include "io_drivers/can/can_frontend.hpp"
#include "io_drivers/can/can_socket.hpp"
#include "io_drivers/lcm/lcm_frontend.hpp"
#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/serial/serial_frontend.hpp"
#include "plant_hil/loopback/loopback_frontend.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/app/log_writer.hpp"
#include "rt_app/app/program_util.hpp"
#include "rt_app/app/rt_node.hpp"
#include "rt_app/app/split_rt_loop.hpp"
#include "rt_app/config/data_dir.hpp"
#include "rt_app/control/protection.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/scenario/inverter_controller.hpp"
#include "rt_app/security/auth_config.hpp"

namespace {

using namespace svoc;
std::atomic<app::RtNode*> g_node{nullptr};
volatile std::sig_atomic_t g_split_signal = 0;
void OnSignal(int sig) {
  if (auto* n = g_node.load()) n->RequestStop(app::StopCause::kSignal, sig);
}

// --ops-url: the [hil] table's checks (security::CheckBusUrl), and not the control bus (compared by
// group and port). "" and the canonical URL in *canonical, or the reason.
std::string CheckOpsUrl(const std::string& url, const app::HilConfig& hil, bool lcm_plant, std::string* canonical) {
  io::LcmUrl ops, control;
  std::string why = security::CheckBusUrl(url, hil.allow_lan, &ops);
  if (why.empty() && lcm_plant && io::ParseLcmUrl(hil.control_url, &control, nullptr) && ops.SameBus(control)) {
    why = url + " is the control bus ([hil] control_url = " + hil.control_url + "): the ops bus must differ in group or port";
  }
  if (why.empty()) *canonical = ops.text;
  return why;
}

// --histogram FILE can be written (the whole-file writer's temporary made in its folder, then
// removed): false and the reason on stderr if not. The file itself is written whole at the end.
bool CanWriteHistogram(const std::string& path) {
  try {
    out::AtomicFile probe(path);
    return true;
  } catch (const out::WriteError& e) {
    std::cerr << "svoc-rt: --histogram " << e.what() << "\n";
    return false;
  }
}

// --period-ns (a timing study) other than the controller's ts_s: said, since the controller then runs
// slower or faster than real time. The table's [rt] period_ns must equal ts_s (param_table.hpp).
void NoteOtherPeriod(const app::RtNodeOptions& o) {
  const std::int64_t want = app::ExpectedPeriodNs(o.cp.ts_s);
  if (o.rt.clock != "wallclock" || o.rt.period_ns == want) return;
  std::cerr << "svoc-rt: NOTE: --period-ns " << o.rt.period_ns << " is not the controller's ts_s (" << want
            << " ns): the controller runs " << static_cast<double>(want) / static_cast<double>(o.rt.period_ns)
            << " x real time\n";
}

// The start line, printed by the RT thread once it is set up: the degradation is what it really got.
std::function<void(std::uint32_t)> StartLine(std::string controller, std::string clock, std::string fe_name, int fifo,
                                             std::string cpus) {
  return [=](std::uint32_t degraded) {
    const bool fifo_refused = (degraded & rt::kDegradedFifo) != 0;
    std::fprintf(stderr, "svoc-rt: %s controller, %s clock, front end %s, FIFO %d%s cpus [%s], degraded: %s\n",
                 controller.c_str(), clock.c_str(), fe_name.c_str(), fifo, fifo_refused ? " REFUSED (SCHED_OTHER)" : "",
                 cpus.c_str(), rt::DescribeDegraded(degraded).c_str());
  };
}

// The command line, as parsed (defaults: the parameter table's).
struct Args {
  std::string config_path = app::DataPath("config/svoc.toml");
  std::string frontend = "lcm", clock, controller = "svoc", scenario_path, histogram_path;
  std::string cpus, io_cpus, o_log, lcm_io;
  int priority = -1, io_priority = -1, decimate = 0;
  std::uint64_t steps = 0;
  std::int64_t period_ns = 0;
  bool no_full = false, quiet = false, no_mlock = false;
  // Board link (--frontend can | serial), docs/HIL.md "Board link".
  std::string can_if = "vcan0", can_variant = "fd", serial_dev;
  double can_bitrate = 0.0, can_dbitrate = 5e6, link_max_load = -1.0;
  std::uint32_t baud = 5000000;
  bool no_budget = false, arm = false;
  std::string link;  // --frontend can: empty = [split] link (per-sample: the 20 kHz exchange)
  std::string ops_url, key_file;
  int inverter = 0;  // a microgrid scenario's inverter, 1..N (0: not given)
};

void AddOptions(CLI::App& cli, Args& a) {
  cli.footer("Exit codes: 0 ok; 3 the run ended with a latched protection trip in force (gates off until an operator\n"
             "reset; \"ended TRIPPED\" on stderr names the cause); 1 the run failed (stalled, refused, the front end or\n"
             "the plant failed); 2 bad arguments or config (nothing was opened).\n" +
             app::DataDirHelp());
  cli.add_option("-c,--config", a.config_path, "parameter table")->check(CLI::ExistingFile)->capture_default_str();
  cli.add_option("--frontend", a.frontend, "front end")->check(CLI::IsMember({"lcm", "loopback", "can", "serial"}));
  cli.add_option("--can-if", a.can_if, "can: SocketCAN interface (default vcan0)");
  cli.add_option("--can-variant", a.can_variant, "can: protocol variant classic | fd (default fd)")
      ->check(CLI::IsMember({"classic", "fd"}));
  cli.add_option("--can-bitrate", a.can_bitrate, "can: nominal bit rate of the physical bus, bit/s, for the bus budget (0 = vcan: no budget)")
      ->check(CLI::Range(0.0, 1e7));
  cli.add_option("--can-dbitrate", a.can_dbitrate, "can: CAN FD data-phase bit rate, bit/s (default 5e6)")->check(CLI::Range(1e4, 2e7));
  cli.add_option("--link-max-load", a.link_max_load, "can/serial: refuse a bus load above this (default 0.8 CAN, 0.95 serial)")
      ->check(CLI::Range(0.01, 1.0));
  cli.add_option("--serial-dev", a.serial_dev, "serial: tty device (a pty slave, /dev/ttyUSB0, ...)");
  cli.add_option("--baud", a.baud, "serial: baud rate (default 5000000; non-standard rates via BOTHER)")->check(CLI::Range(1200u, 50000000u));
  cli.add_option("--ops-url", a.ops_url, "LCM URL of the ops bus (telemetry, status, setpoints; default [hil] ops_url, "
                 "loopback: none; memq:// = in-process, nothing on the network, --log still written)");
  cli.add_flag("--arm", a.arm, "can/serial: required to drive REAL hardware (a CAN interface that is not vcan*, a "
               "serial device that is not a pty); the virtual links (vcan, pty) need no arming");
  cli.add_option("--key-file", a.key_file, "command authentication key (default: $SVOC_KEY_FILE, else [security] key_file; "
                 "`svoc-fault keygen` makes one); with --inverter K of a microgrid of N >= 2: inverter K's key (the "
                 "one svoc-plant holds for it: --inverter-key K=FILE, else its --key-file)");
  cli.add_option("--link", a.link, std::string("can: the link, ") + board::kLinkForms + "; can / canfd run the split "
                 "control at the highest exchange rate the bus allows (default: [split] link, per-sample without it)");
  cli.add_flag("--no-budget", a.no_budget, "serial: do not check the baud rate against the exchange rate (a pty has no rate)");
  cli.add_option("--clock", a.clock, "cycle clock (default: [rt] clock)")->check(CLI::IsMember({"lockstep", "wallclock"}));
  cli.add_option("--lcm-io", a.lcm_io, "LCM socket I/O on the loop thread or an I/O thread (default: [rt] lcm_io)")
      ->check(CLI::IsMember({"auto", "inline", "thread"}));
  cli.add_option("--controller", a.controller, "controller")->check(CLI::IsMember(svoc::app::ControllerNames()));
  cli.add_option("-s,--scenario", a.scenario_path, "scenario: initial setpoint and setpoint events by sample; stops at its end")
      ->check(CLI::ExistingFile);
  cli.add_option("--period-ns", a.period_ns, "wall-clock period (default [rt] period_ns)")->check(CLI::Range(10000, 10000000));
  cli.add_option("--steps", a.steps, "stop after N samples (overrides the scenario's length), 1 .. 2^62")
      ->check(CLI::Range(1.0, 4.611686018427388e18));
  cli.add_option("--priority", a.priority, "SCHED_FIFO priority of the loop (0 = none; default [rt] fifo_priority, lock-step: lockstep_fifo_priority)")
      ->check(CLI::Range(0, 99));
  cli.add_option("--cpus", a.cpus, "CPU list of the loop thread (default [rt] cpus; \"none\" = no pinning)");
  cli.add_option("--io-priority", a.io_priority, "SCHED_FIFO priority of the LCM I/O thread")->check(CLI::Range(0, 99));
  cli.add_option("--io-cpus", a.io_cpus, "CPU list of the LCM I/O thread (\"none\" = no pinning)");
  cli.add_option("--telemetry-decimate", a.decimate, "publish SVOC_TELEM every N-th sample")->check(CLI::Range(1, 100000));
  cli.add_flag("--no-full-telemetry", a.no_full, "do not publish SVOC_TELEM_FULL");
  cli.add_flag("--no-mlock", a.no_mlock, "skip mlockall");
  cli.add_option("--log", a.o_log, "write full-rate telemetry + status to this LCM log (lossless; lcm-logplayer replays it)");
  cli.add_option("--histogram", a.histogram_path, "write the wake-up latency histogram (cyclictest -h format)");
  cli.add_option("--inverter", a.inverter, "a microgrid scenario: the inverter this process controls, 1..N (its rating, "
                 "start and setpoint; its own channels SVOC_MEAS_K, SVOC_CMD_K, ... when N > 1); default 1 when N = 1")
      ->check(CLI::Range(1, io::lcm_channels::kMaxInverters));
  cli.add_flag("-q,--quiet", a.quiet, "print only the summary");
}

// A microgrid scenario: this process is inverter a.inverter of N (docs/HIL.md "Microgrid HIL"): the
// controller for its rating, its channels, setpoint at t = 0 and start, as the in-process run has
// them. 0, or 2 with the reason on stderr.
int ConfigureInverter(const Args& a, const sim::Scenario& sc, app::RtNodeOptions* o) {
  const int n = static_cast<int>(sc.microgrid.inverters.size());
  if (!sc.microgrid.present) {
    if (a.inverter != 0) {
      std::cerr << "svoc-rt: --inverter: " << sc.file << " is not a microgrid scenario (no [microgrid])\n";
      return 2;
    }
    return 0;
  }
  if (a.frontend != "lcm") {
    std::cerr << "svoc-rt: " << sc.file << ": a microgrid scenario runs against svoc-plant (--frontend lcm) only\n";
    return 2;
  }
  const int k = a.inverter != 0 ? a.inverter : (n == 1 ? 1 : 0);
  if (k < 1 || k > n) {
    std::cerr << "svoc-rt: --inverter: " << sc.file << " has " << n << " inverters: give --inverter 1.." << n
              << (a.inverter != 0 ? " (got " + std::to_string(a.inverter) + ")" : std::string()) << "\n";
    return 2;
  }
  const sim::MicrogridInverter& inv = sc.microgrid.inverters[static_cast<std::size_t>(k - 1)];
  o->cp = sim::ControllerForInverter(o->cp, inv);
  o->channels = io::lcm_channels::ChannelsOf(k, n);
  o->initial = inv.initial;
  o->start_sample = static_cast<std::uint64_t>(std::llround(inv.start_s / o->cp.ts_s));
  o->microgrid = true;
  return 0;
}

// What the parameter table gives the run besides the node options.
struct Tables {
  app::HilConfig hil;
  plant::PlantConfig pc;  // loopback front end
  sim::Scenario sc;
  security::SecurityConfig sec;
  app::SplitTableConfig split;
};

// "" (empty) and v unchanged; "none": no pinning; else a CPU list. False if it is not one.
bool CpuOption(const std::string& s, std::vector<int>* v) {
  if (s.empty()) return true;
  if (s == "none") {
    v->clear();
    return true;
  }
  return rt::ParseCpuList(s, v);
}

// The command line's overrides of the [rt] table (placement, clock, telemetry).
void ApplyRtOverrides(const Args& a, app::RtConfig* rt) {
  if (!a.clock.empty()) rt->clock = a.clock;
  if (!a.lcm_io.empty()) rt->lcm_io = a.lcm_io;
  if (a.period_ns > 0) rt->period_ns = a.period_ns;
  if (rt->clock == "lockstep") {  // simulated time: the lock-step placement (docs/HIL.md)
    rt->fifo_priority = rt->lockstep_fifo_priority;
    rt->io_fifo_priority = rt->lockstep_io_fifo_priority;
  }
  if (a.priority >= 0) rt->fifo_priority = a.priority;
  if (a.io_priority >= 0) rt->io_fifo_priority = a.io_priority;
  if (a.decimate > 0) rt->telemetry_decimate = a.decimate;
  if (a.no_full) rt->telemetry_full = false;
  if (a.no_mlock) rt->lock_memory = false;
}

// Loads the parameter table and the scenario and applies the command line to the node options.
// 0, or 2 with the reason on stderr (bad config, CPU list, ops URL, memory).
int Configure(const Args& a, app::RtNodeOptions* o, Tables* t) {
  try {
    const app::ParameterTable pt = app::LoadParameterTable(a.config_path, {.rt = true, .hil = true, .security = true});
    o->cp = pt.controller;
    o->rt = pt.rt;
    t->hil = pt.hil;
    t->pc = pt.plant;
    t->sec = pt.security;
    t->split = pt.split;
    if (!a.scenario_path.empty()) {
      t->sc = sim::LoadScenario(a.scenario_path, o->cp);
    }
  } catch (const config::ConfigError& e) {
    std::cerr << "svoc-rt: " << e.what() << "\n";
    return 2;
  }
  if (a.scenario_path.empty() && a.inverter != 0) {
    std::cerr << "svoc-rt: --inverter needs a microgrid --scenario\n";
    return 2;
  }
  if (const int rc = ConfigureInverter(a, t->sc, o); rc != 0) return rc;
  if (!CpuOption(a.cpus, &o->rt.cpus) || !CpuOption(a.io_cpus, &o->rt.io_cpus)) {
    std::cerr << "svoc-rt: bad CPU list\n";
    return 2;
  }
  ApplyRtOverrides(a, &o->rt);
  if (!a.quiet) NoteOtherPeriod(*o);
  control::ParseControllerKind(a.controller, &o->kind);
  o->ops_url = a.frontend == "loopback" ? "" : t->hil.ops_url;  // the board links keep the operator's ops bus
  if (!a.ops_url.empty()) {
    const std::string why = CheckOpsUrl(a.ops_url, t->hil, a.frontend == "lcm", &o->ops_url);
    if (!why.empty()) {
      std::cerr << "svoc-rt: --ops-url " << why << " (" << a.config_path << ")\n";
      return 2;
    }
  }
  o->plant_status = a.frontend == "lcm";
  o->quiet = a.quiet;
  o->log_path = a.o_log;
  const std::uint64_t ring = a.o_log.empty() ? 0 : app::LogWriter::RingBytes(static_cast<std::size_t>(o->rt.log_queue_batches),
                                                                             app::TelemetryLogSlotBytes());
  if (const std::string m = app::CheckMemoryFits(o->rt, ring, rt::ReadMemAvailableBytes()); !m.empty()) {
    std::cerr << "svoc-rt: " << a.config_path << ": " << m << "\n";
    return 2;
  }
  if (!a.scenario_path.empty()) {
    o->scenario = &t->sc;
    o->stop_after_samples = static_cast<std::uint64_t>(std::llround(t->sc.duration_s / o->cp.ts_s));
  }
  if (a.steps) o->stop_after_samples = a.steps;
  return 0;
}

// --frontend can: the bus budget is a configuration check (refused: nullptr, exit 2, nothing opened).
std::unique_ptr<io::FrontEnd> MakeCanFrontEnd(const Args& a, app::RtNodeOptions* o) {
  io::CanFrontEndConfig cc;
  cc.ifname = a.can_if;
  cc.variant = a.can_variant == "fd" ? board::Variant::kFd : board::Variant::kClassic;
  cc.exchange_rate_hz = 1.0 / o->cp.ts_s;  // one exchange per controller step
  cc.bus.kind = a.can_bitrate <= 0.0 ? board::LinkKind::kVcan
                                     : (cc.variant == board::Variant::kFd ? board::LinkKind::kFd : board::LinkKind::kClassic);
  cc.bus.nominal_bps = a.can_bitrate > 0.0 ? a.can_bitrate : 1e6;
  cc.bus.data_bps = a.can_dbitrate;
  if (a.link_max_load > 0.0) cc.bus.max_load = a.link_max_load;
  const board::BudgetReport b = board::ComputeBudget(cc.bus, cc.exchange_rate_hz);
  if (!b.ok) {
    std::cerr << "svoc-rt: --frontend can: bus budget refused: " << b.message << "\n";
    return nullptr;
  }
  o->hardware = a.can_if.rfind("vcan", 0) != 0;  // a real CAN interface drives hardware
  return std::make_unique<io::CanFrontEnd>(cc);
}

// --frontend serial: needs --serial-dev; the baud rate is checked against the exchange rate.
std::unique_ptr<io::FrontEnd> MakeSerialFrontEnd(const Args& a, app::RtNodeOptions* o) {
  if (a.serial_dev.empty()) {
    std::cerr << "svoc-rt: --frontend serial needs --serial-dev\n";
    return nullptr;
  }
  io::SerialFrontEndConfig sc;
  sc.device = a.serial_dev;
  sc.baud = a.baud;
  sc.sample_period_s = o->cp.ts_s;
  sc.enforce_budget = !a.no_budget;
  if (a.link_max_load > 0.0) sc.max_load = a.link_max_load;
  if (sc.enforce_budget) {
    const board::BusConfig bus{board::LinkKind::kSerial, static_cast<double>(a.baud), 0.0, sc.max_load, 10};
    const board::BudgetReport b = board::ComputeBudget(bus, 1.0 / sc.sample_period_s);
    if (!b.ok) {
      std::cerr << "svoc-rt: --frontend serial: bus budget refused: " << b.message << "\n";
      return nullptr;
    }
  }
  // A pty (also through a symlink, as a test's unpluggable link makes) is the emulator; anything
  // else is hardware.
  std::error_code ec;
  const std::string real = std::filesystem::canonical(a.serial_dev, ec).string();
  o->hardware = (ec ? a.serial_dev : real).rfind("/dev/pts/", 0) != 0;
  return std::make_unique<io::SerialFrontEnd>(sc);
}

// The front end of --frontend (not opened yet); nullptr with the reason on stderr: exit 2.
std::unique_ptr<io::FrontEnd> MakeFrontEnd(const Args& a, const Tables& t, app::RtNodeOptions* o) {
  if (a.frontend == "can") return MakeCanFrontEnd(a, o);
  if (a.frontend == "serial") return MakeSerialFrontEnd(a, o);
  if (a.frontend == "lcm") {
    io::LcmFrontEndOptions lo;
    lo.url = t.hil.control_url;
    lo.measurement_channel = o->channels.measurement;
    lo.command_channel = o->channels.command;
    if (o->microgrid) {  // the other inverters' measurements and every command: dropped by the kernel
      const int n = static_cast<int>(t.sc.microgrid.inverters.size());
      for (int k = 1; k <= n; ++k) {
        const io::lcm_channels::InverterChannels c = io::lcm_channels::ChannelsOf(k, n);
        if (c.measurement != o->channels.measurement) lo.drop_in_kernel.push_back(c.measurement);
        lo.drop_in_kernel.push_back(c.command);
      }
    }
    lo.io_fifo_priority = o->rt.io_fifo_priority;
    lo.io_cpus = o->rt.io_cpus;
    lo.inline_io = app::LcmIoInline(o->rt);
    return std::make_unique<io::LcmFrontEnd>(lo);
  }
  return std::make_unique<io::LoopbackFrontEnd>(t.pc.params, o->cp.ts_s);
}

// Real hardware only with --arm; commands on a networked ops bus only signed ([security] require_auth:
// no key, no start). 0, or 2 with the reason on stderr.
int CheckArmAndAuth(const Args& a, const Tables& t, app::RtNodeOptions* o) {
  const std::string& link = a.frontend == "can" ? a.can_if : a.serial_dev;
  if (o->hardware && !a.arm) {
    std::cerr << "svoc-rt: --frontend " << a.frontend << " on " << link
              << " drives REAL hardware (not vcan / a pty): refusing without --arm (nothing was opened)\n";
    return 2;
  }
  if (o->hardware) std::fprintf(stderr, "svoc-rt: ARMED: driving real hardware on %s\n", link.c_str());
  if (security::IsNetworkUrl(o->ops_url)) {
    try {
      o->auth = security::LoadAuthSetup(a.key_file, t.sec);
    } catch (const security::AuthError& e) {
      std::cerr << "svoc-rt: " << e.what() << "\n";
      return 2;
    }
    if (!o->auth.require_auth) {
      std::cerr << "svoc-rt: WARNING: [security] require_auth = false: setpoints on " << o->ops_url
                << " are accepted from anyone on the bus, unauthenticated\n";
    }
  }
  std::cerr << security::LanWarnings("svoc-rt", {{"[hil] ops_url", o->ops_url},
                                                 {"[hil] control_url", a.frontend == "lcm" ? t.hil.control_url : std::string()}});
  return 0;
}

// The summary and safety lines on stdout (and the trip / log-loss warnings on stderr). Returns the exit
// code: rc, or 3 if it was 0 and the run ended tripped.
int PrintSummary(const app::RtNode& node, int rc) {
  const app::RtSummary& s = node.summary();
  const auto& lat = node.runner().latency();
  const auto& cmp = node.runner().compute();
  const rt::MemoryUse mu = rt::ReadMemoryUse();
  auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1e3; };
  std::printf(
      "svoc-rt: summary samples=%llu cycles=%llu wall_s=%.3f steps_per_s=%.0f realtime_factor=%.3f "
      "latency_us p50=%.0f p99=%.0f p999=%.0f max=%.1f compute_us p50=%.0f p99=%.0f max=%.1f "
      "overruns=%llu tripped=%d stalls=%llu duplicates=%llu rx=%llu tx=%llu rx_dropped=%llu tx_dropped=%llu "
      "gaps=%llu telemetry_dropped=%llu setpoints_rejected=%llu auth_rejected=%llu rss_kb=%lld degraded=%s\n",
      (unsigned long long)s.samples, (unsigned long long)s.cycles, s.wall_s, s.steps_per_s, s.realtime_factor,
      us(lat.PercentileNs(0.5)), us(lat.PercentileNs(0.99)), us(lat.PercentileNs(0.999)), us(lat.max_ns()),
      us(cmp.PercentileNs(0.5)), us(cmp.PercentileNs(0.99)), us(cmp.max_ns()),
      (unsigned long long)s.overruns, s.tripped ? 1 : 0, (unsigned long long)s.stalls,
      (unsigned long long)s.duplicates, (unsigned long long)s.fe.rx, (unsigned long long)s.fe.tx,
      (unsigned long long)s.fe.rx_dropped, (unsigned long long)s.fe.tx_dropped, (unsigned long long)s.fe.counter_gaps,
      (unsigned long long)s.telemetry_dropped, (unsigned long long)s.setpoints_rejected,
      (unsigned long long)s.auth.rejected(), (long long)mu.rss_kb,
      rt::DescribeDegraded(s.degraded).c_str());
  std::printf("svoc-rt: safety trip=%s meas_timeouts=%llu sessions=%llu resets=%llu meas_rejected=%llu fragments_dropped=%llu",
              control::TripCauseName(s.trip.cause), (unsigned long long)s.meas_timeouts,
              (unsigned long long)s.sessions, (unsigned long long)s.resets, (unsigned long long)s.meas_rejected,
              (unsigned long long)s.fragments_dropped);
  if (s.logging) {
    std::printf(" log_written=%llu log_dropped=%llu log_dropped_full=%llu log_errors=%llu",
                (unsigned long long)s.log.written, (unsigned long long)s.log.dropped(),
                (unsigned long long)s.log.dropped_full, (unsigned long long)s.log.errors);
  }
  std::printf("\n");
  if (s.trip.tripped()) {
    std::fprintf(stderr, "svoc-rt: ended TRIPPED: %s\n", control::Describe(s.trip).c_str());
    if (rc == 0) rc = 3;
  }
  if (s.logging && s.log.dropped()) {
    std::fprintf(stderr, "svoc-rt: WARNING: the log lost %llu events (%llu: disk too slow, %llu: write failed); "
                 "the RT loop was not affected\n", (unsigned long long)s.log.dropped(),
                 (unsigned long long)s.log.dropped_full, (unsigned long long)s.log.dropped_write);
  }
  return rc;
}

// The controller's protection and the board link's own counters (what the link faults did).
void PrintControllerAndLink(const app::RtNode& node, const io::FrontEnd* fe) {
  const control::Telemetry& ct = node.controller_telemetry();
  std::printf("svoc-rt: controller %s; bad_input_samples=%llu lost_samples=%llu\n",
              ct.trip.tripped() ? control::Describe(ct.trip).c_str() : "no trip",
              (unsigned long long)ct.bad_input_samples, (unsigned long long)ct.lost_samples);
  if (const auto* cf = dynamic_cast<const io::CanFrontEnd*>(fe)) {
    const io::CanLinkStats& l = cf->link_stats();
    std::printf("svoc-rt: link can decode_ok=%llu repeated=%llu bad_counter=%llu lost_frames=%llu bad_length=%llu "
                "incomplete_groups=%llu error_frames=%llu bus_errors=%llu bus_off=%llu restarted=%llu "
                "iface_down_events=%llu heartbeats_rx=%llu faults_rx=%llu last_fault_code=%u\n",
                (unsigned long long)l.rx.ok, (unsigned long long)l.rx.repeated, (unsigned long long)l.rx.bad_counter,
                (unsigned long long)l.rx.lost_frames, (unsigned long long)l.rx.bad_length,
                (unsigned long long)l.rx.incomplete_groups, (unsigned long long)l.error_frames,
                (unsigned long long)l.bus_errors, (unsigned long long)l.bus_off, (unsigned long long)l.restarted,
                (unsigned long long)cf->socket_stats().iface_down_events, (unsigned long long)l.heartbeats_rx,
                (unsigned long long)l.faults_rx, static_cast<unsigned>(l.last_fault.code));
  } else if (const auto* sf = dynamic_cast<const io::SerialFrontEnd*>(fe)) {
    const io::SerialLinkStats& l = sf->link_stats();
    std::printf("svoc-rt: link serial decode_ok=%llu crc_errors=%llu framing_errors=%llu bad_length=%llu repeated=%llu "
                "bad_counter=%llu lost_frames=%llu hangups=%llu reopens=%llu heartbeats_rx=%llu faults_rx=%llu "
                "last_fault_code=%u\n",
                (unsigned long long)l.rx.ok, (unsigned long long)l.rx.crc_errors, (unsigned long long)l.rx.framing_errors,
                (unsigned long long)l.rx.bad_length, (unsigned long long)l.rx.repeated, (unsigned long long)l.rx.bad_counter,
                (unsigned long long)l.rx.lost_frames, (unsigned long long)l.hangups, (unsigned long long)l.reopens,
                (unsigned long long)l.heartbeats_rx, (unsigned long long)l.faults_rx,
                static_cast<unsigned>(l.last_fault.code));
  }
}

// --histogram FILE at the end, whole (a temporary renamed into place) or not at all; a failed write turns
// an ok exit into 1, with the reason on stderr.
int WriteHistogram(const std::string& path, const app::RtNode& node, int rc) {
  try {
    out::WriteWholeFile(path, node.runner().latency().CyclictestText());
    return rc;
  } catch (const out::WriteError& e) {
    std::fprintf(stderr, "svoc-rt: --histogram %s\n", e.what());
    return rc == 0 ? 1 : rc;
  }
}

std::atomic<app::SplitRtLoop*> g_split{nullptr};
void OnSplitSignal(int sig) {
  g_split_signal = sig;
  if (auto* l = g_split.load()) l->RequestStop();
}

// --frontend can with a split link: -1 not split (the per-sample front end), else the exit code.
int RunSplitIfAsked(const Args& a, const Tables& t, const app::RtNodeOptions& o) {
  if (a.frontend != "can") return -1;
  const std::string text = a.link.empty() ? t.split.link : a.link;
  board::LinkSpec spec;
  std::string err;
  if (!board::ParseLinkSpec(text, &spec, &err)) {
    std::cerr << "svoc-rt: --link " << err << "\n";
    return 2;
  }
  if (!spec.split) return -1;
  spec.bus.max_load = a.link_max_load > 0.0 ? a.link_max_load : t.split.max_load;
  const board::SplitExchange ex =
      board::ChooseSplitExchange(spec.bus, board::SplitFrames(spec.bus.kind), o.cp.ts_s, t.split.host_allowance_s);
  if (!ex.ok) {
    std::cerr << "svoc-rt: --link " << text << ": " << ex.reason << " (nothing was opened)\n";
    return 2;
  }
  const bool hardware = a.can_if.rfind("vcan", 0) != 0;
  if (hardware && !a.arm) {
    std::cerr << "svoc-rt: --frontend can on " << a.can_if
              << " drives REAL hardware (not vcan): refusing without --arm (nothing was opened)\n";
    return 2;
  }
  if (hardware) std::fprintf(stderr, "svoc-rt: ARMED: driving real hardware on %s\n", a.can_if.c_str());
  const board::core::SplitVariant v =
      spec.bus.kind == board::LinkKind::kFd ? board::core::SplitVariant::kFd : board::core::SplitVariant::kClassic;
  app::SplitCanHost host(o.kind, o.cp, ex, v);
  if (o.scenario) {
    const auto init = host.controller().SetSetpoint(o.scenario->initial);
    if (!init.ok()) {
      std::cerr << "svoc-rt: " << o.scenario->file << ": [initial]: " << control::Describe(init) << "\n";
      return 2;
    }
  }
  struct SocketLink final : app::SplitFrameLink {
    io::CanSocket sock;
    bool Send(const board::CanFrame& f) noexcept override { return sock.Send(f); }
    bool Receive(board::CanFrame* f) noexcept override {
      io::CanRxFrame rx;
      for (;;) {
        const io::CanRxKind k = sock.Receive(&rx);
        if (k == io::CanRxKind::kData) {
          *f = rx.frame;
          return true;
        }
        if (k != io::CanRxKind::kError) return false;
      }
    }
    void WaitReadable(std::int64_t ns) noexcept override { sock.WaitReadable(ns); }
  } link;
  io::CanSocketConfig cc;
  cc.ifname = a.can_if;
  cc.fd = spec.bus.kind == board::LinkKind::kFd;
  if (!link.sock.Open(cc, &err)) {
    std::cerr << "svoc-rt: --link " << text << " on " << a.can_if << ": " << err << "\n";
    return 1;
  }
  std::printf("svoc-rt: split link %s on %s: exchange %.1f Hz (20 kHz / %d), D = %d samples (%.0f us), bus load %.1f %%\n",
              text.c_str(), a.can_if.c_str(), ex.rate_hz, ex.divider, ex.delay_samples, ex.latency_s * 1e6, ex.load * 100.0);
  std::fflush(stdout);
  app::SplitRtLoop loop(host, link, o.scenario, o.cp.ts_s, o.stop_after_samples);
  g_split = &loop;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, OnSplitSignal);
  int rc = loop.Run();
  g_split = nullptr;
  const app::SplitRtStats& s = loop.stats();
  const control::TripInfo& trip = host.controller().telemetry().trip;
  std::printf("svoc-rt: split run ended: exchanges=%llu last_sample=%llu frames_rx=%llu frames_tx=%llu tx_dropped=%llu "
              "heartbeats=%llu rx_rejected=%u setpoint_events=%llu trip=%s\n",
              (unsigned long long)host.exchanges(), (unsigned long long)host.last_sample(),
              (unsigned long long)s.frames_rx, (unsigned long long)s.frames_tx, (unsigned long long)s.tx_dropped,
              (unsigned long long)host.heartbeats_sent(), host.rx_counters().rejected(),
              (unsigned long long)s.setpoint_events, control::TripCauseName(trip.cause));
  if (s.idle_timeout) std::fprintf(stderr, "svoc-rt: split: no frame from the board for 10 s: the run failed\n");
  if (const int sig = g_split_signal; sig != 0) return 128 + sig;
  if (rc == 0 && trip.tripped()) {
    std::fprintf(stderr, "svoc-rt: ended TRIPPED: %s\n", control::Describe(trip).c_str());
    rc = 3;
  }
  return rc;
}

int Main(int argc, char** argv) {
  CLI::App cli{"svoc-rt: the real-time S-VOC controller process (HIL over LCM; the board over SocketCAN or serial)"};
  Args a;
  AddOptions(cli, a);
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = cli.exit(e);
    return rc == 0 ? 0 : 2;
  }
  app::RtNodeOptions o;
  Tables t;  // outlives the node (o.scenario points into it)
  if (const int rc = Configure(a, &o, &t); rc != 0) return rc;
  if (const int rc = RunSplitIfAsked(a, t, o); rc >= 0) return rc;
  std::unique_ptr<io::FrontEnd> fe = MakeFrontEnd(a, t, &o);
  if (!fe) return 2;
  if (const int rc = CheckArmAndAuth(a, t, &o); rc != 0) return rc;
  // An unwritable --histogram is refused before anything runs.
  if (!a.histogram_path.empty() && !CanWriteHistogram(a.histogram_path)) return 2;
  std::string err;
  if (!fe->Open(&err)) {
    std::cerr << "svoc-rt: front end " << fe->name() << ": " << err << "\n";
    return 1;
  }
  if (!a.quiet) o.on_started = StartLine(a.controller, o.rt.clock, fe->name(), o.rt.fifo_priority, a.cpus);
  app::RtNode node(o, *fe);
  if (!node.Start(&err)) {
    std::cerr << "svoc-rt: " << err << "\n";
    return 1;
  }
  g_node = &node;
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) std::signal(sig, OnSignal);
  int rc = node.Run();
  g_node = nullptr;
  fe->Close();
  std::printf("svoc-rt: run ended: %s\n", node.summary().DescribeStop().c_str());
  rc = PrintSummary(node, rc);
  PrintControllerAndLink(node, fe.get());
  if (!a.histogram_path.empty()) rc = WriteHistogram(a.histogram_path, node, rc);
  return rc;
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
