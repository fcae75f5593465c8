// svoc-board-emu: the gate-driver board emulator on SocketCAN or a serial line, driving the virtual
// plant of config/svoc.toml [plant], lock-step with the controller (docs/BOARD_PROTOCOL.md).
//   svoc-board-emu --can vcan0 --variant fd --samples 20000
//   svoc-board-emu --serial /dev/ttyUSB1 --baud 5000000
//   svoc-board-emu --can vcan0 --scenario scenarios/paper/fig11_fault_a_0p1.toml --record board.csv
//   svoc-board-emu --can vcan0 --mode split --link canfd:1M/5M -s scenarios/paper/fig11_fault_a_0p1.toml
// --mode split: the board's half of the split control (io_drivers/board/core SplitBoard) every sample,
// protocol v2's frames at the exchange rate the link allows (docs/BOARD_PROTOCOL.md section 9),
// lock-step: the reference answering exchange k is awaited at sample k + D (split_emu.hpp).
// With --scenario the plant is the scenario's (its load, the gates-off pre-roll, its grid events by
// sample: sim::ScenarioPlant's wiring) and the run lasts the scenario's samples, so a lock-step run
// against `svoc-rt --frontend can|serial -s SAME` reproduces the in-process simulator up to the
// protocol's quantisation (docs/HIL.md "Board link").
// Exit codes: 0 ok, 1 open / plant failure / --record not written, 2 bad arguments / configuration,
// 128 + signal interrupted (SIGINT 130, SIGTERM 143, SIGHUP 129: the record holds the run up to there).
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "plant_hil/playback/scenario_player.hpp"
#include "rt_app/config/data_dir.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/output/stop_signal.hpp"
#include "rt_app/scenario/scenario.hpp"

#include "plant_hil/board_emulator/board_emulator.hpp"
#include "plant_hil/board_emulator/can_board_link.hpp"
#include "plant_hil/board_emulator/can_split_link.hpp"
#include "plant_hil/board_emulator/split_emu.hpp"
#include "plant_hil/board_emulator/serial_board_link.hpp"
#include "plant_hil/model/plant_config.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/param_table/param_table.hpp"

namespace {
void PrintDecoder(const svoc::board::SerialDecodeStats& d) {
  std::printf("svoc-board-emu: decoder serial ok=%llu crc_errors=%llu framing_errors=%llu bad_length=%llu "
              "unknown_type=%llu repeated=%llu bad_counter=%llu lost_frames=%llu\n",
              (unsigned long long)d.ok, (unsigned long long)d.crc_errors, (unsigned long long)d.framing_errors,
              (unsigned long long)d.bad_length, (unsigned long long)d.unknown_type, (unsigned long long)d.repeated,
              (unsigned long long)d.bad_counter, (unsigned long long)d.lost_frames);
}
void PrintDecoder(const svoc::board::CanDecodeStats& d) {
  std::printf("svoc-board-emu: decoder can ok=%llu unknown_id=%llu bad_length=%llu repeated=%llu bad_counter=%llu "
              "lost_frames=%llu\n",
              (unsigned long long)d.ok, (unsigned long long)d.unknown_id, (unsigned long long)d.bad_length,
              (unsigned long long)d.repeated, (unsigned long long)d.bad_counter, (unsigned long long)d.lost_frames);
}
// One row of --record: the measurement sent, the board's status, the reference and gates applied,
// and (cmd_*) the valid command the board accepted for this sample as decoded from the wire (cmd_ok
// = 0: none, the last reference was held): what the link delivered.
void RecordRow(svoc::out::AtomicFile& rec, long long k, const svoc::board::BoardEmulator& emu) {
  const auto& m = emu.last_measurement();
  const auto& o = emu.last_output();
  const bool ok = emu.logic().has_command();
  const auto& c = emu.logic().command();
  rec.Printf("%lld,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u,%d,%.17g,%.17g,%.17g,%d,"
             "%d,%.17g,%.17g,%.17g,%d\n", k,
             m.i_inv_a[0], m.i_inv_a[1], m.i_inv_a[2], m.v_pcc_v[0], m.v_pcc_v[1], m.v_pcc_v[2], m.v_grid_v[0],
             m.v_grid_v[1], m.v_grid_v[2], m.v_dc_v, static_cast<unsigned>(emu.logic().status()),
             emu.logic().latched() ? 1 : 0, o.u_leg_v[0], o.u_leg_v[1], o.u_leg_v[2], o.gates_enabled ? 1 : 0,
             ok ? 1 : 0, ok ? c.ref[0] : 0.0, ok ? c.ref[1] : 0.0, ok ? c.ref[2] : 0.0, ok && c.gate_enable ? 1 : 0);
}


struct Args {
  std::string config_path = svoc::app::DataPath("config/svoc.toml"), can_if, serial_dev, variant = "fd";
  std::string mode = "per-sample", link;
  std::uint32_t baud = 5000000;
  long long samples = 0;
  double wait_ms = 1000.0;
  std::string scenario_path, record_path, solver;
  int serial_fd = -1;
};

// -1: parsed; otherwise the exit code.
int ParseArgs(int argc, char** argv, Args* a) {
  CLI::App cli{"svoc-board-emu: gate-driver board emulator (SocketCAN or serial) driving the virtual plant"};
  cli.footer(svoc::app::DataDirHelp());
  cli.add_option("--config", a->config_path, "parameter table ([plant] is used)")->check(CLI::ExistingFile)->capture_default_str();
  auto* o_can = cli.add_option("--can", a->can_if, "SocketCAN interface, e.g. vcan0");
  auto* o_ser = cli.add_option("--serial", a->serial_dev, "serial device")->excludes(o_can);
  cli.add_option("--serial-fd", a->serial_fd, "serial: use this inherited open tty fd (e.g. a pty master)")
      ->excludes(o_can)->excludes(o_ser);
  cli.add_option("-s,--scenario", a->scenario_path, "scenario: load, pre-roll, grid events by sample; --samples defaults to its length")
      ->check(CLI::ExistingFile);
  cli.add_option("--solver", a->solver, "plant solver (default: [plant] solver)")->check(CLI::IsMember({"arkode", "exact"}));
  cli.add_option("--record", a->record_path, "write a CSV per sample: measurement sent, status, reference and gates applied");
  cli.add_option("--variant", a->variant, "CAN variant: classic | fd")->check(CLI::IsMember({"classic", "fd"}));
  cli.add_option("--baud", a->baud, "serial baud rate (non-standard rates via BOTHER)");
  cli.add_option("--samples", a->samples, "samples to run (0 = until interrupted)")->check(CLI::Range(0.0, 4.611686018427388e18));
  cli.add_option("--wait-ms", a->wait_ms, "lock-step wait for each command (split: each reference), ms");
  cli.add_option("--mode", a->mode, "per-sample (every sample's command) | split (the board half of the split control, CAN only)")
      ->check(CLI::IsMember({"per-sample", "split"}))->capture_default_str();
  cli.add_option("--link", a->link, std::string("split: the link, ") + svoc::board::kLinkForms +
                 " (default: [split] link of the config); sets the variant, the exchange rate and the delay D");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {  // bad arguments: exit 2 (CLI11_PARSE would return its own codes)
    const int rc = cli.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (a->serial_fd >= 0) a->serial_dev = "fd:" + std::to_string(a->serial_fd);
  if (a->can_if.empty() == a->serial_dev.empty()) {
    std::fprintf(stderr, "svoc-board-emu: give exactly one of --can, --serial or --serial-fd\n");
    return 2;
  }
  if (a->mode == "split" && (a->can_if.empty() || !a->record_path.empty())) {
    std::fprintf(stderr, "svoc-board-emu: --mode split runs over --can only and without --record\n");
    return 2;
  }
  if (a->mode != "split" && !a->link.empty()) {
    std::fprintf(stderr, "svoc-board-emu: --link: needs --mode split\n");
    return 2;
  }
  return -1;
}

// The plant: the configured one, or the scenario's (sim::ScenarioPlant: load, pre-roll, grid events).
struct GridHook {
  std::optional<svoc::sim::GridEventPlayer> player;
  svoc::plant::Plant* plant = nullptr;
  double ts_s = 0.0;
};
struct EmuPlant {
  svoc::sim::Scenario sc;
  std::unique_ptr<svoc::sim::ScenarioPlant> splant;
  std::unique_ptr<svoc::plant::Plant> bare;
  GridHook hook;
  svoc::plant::Plant& plant() { return splant ? splant->plant() : *bare; }
  static void Before(void* ctx, std::uint64_t k) noexcept {
    auto* h = static_cast<GridHook*>(ctx);
    h->player->Apply(static_cast<double>(k) * h->ts_s, h->plant->grid());
  }
};

// False: the message printed (exit 2).
bool MakePlant(const Args& a, const svoc::app::ParameterTable& t, svoc::plant::PlantConfig pc, long long* samples,
               EmuPlant* p) {
  using namespace svoc;
  if (!a.solver.empty()) pc.solver.kind = a.solver == "exact" ? plant::PlantSolverKind::kExact : plant::PlantSolverKind::kArkode;
  if (a.scenario_path.empty()) {
    p->bare = std::make_unique<plant::Plant>(pc.params, pc.solver);
    return true;
  }
  try {
    p->sc = sim::LoadScenario(a.scenario_path, t.controller);
    sim::RefuseMicrogrid(p->sc, "svoc-board-emu");
    p->splant = std::make_unique<sim::ScenarioPlant>(p->sc, pc.params, pc.solver.kind);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "svoc-board-emu: %s\n", e.what());
    return false;
  }
  p->hook.player.emplace(p->sc);
  p->hook.plant = &p->splant->plant();
  p->hook.ts_s = pc.params.ts_s;
  if (*samples == 0) *samples = std::llround(p->sc.duration_s / pc.params.ts_s);
  return true;
}

// Exit code 128 + signal when interrupted (the message printed), else rc.
int InterruptedRc(int rc, long long k) {
  if (const int sig = svoc::sim::StopSignal().load(); sig != 0) {
    std::fprintf(stderr, "svoc-board-emu: interrupted by %s after %lld samples\n", svoc::sim::SignalName(sig), k);
    return 128 + sig;
  }
  return rc;
}

int RunPerSample(const Args& a, double ts_s, long long samples, EmuPlant& ep) {
  using namespace svoc;
  // The record is written whole or not at all (output/output_set.hpp): it grows as record.partial
  // while the run goes on and is renamed to its name when the run ends (also on SIGINT / SIGTERM /
  // SIGHUP: the rows up to the last whole sample); a write error is exit 1 naming the file.
  std::unique_ptr<out::AtomicFile> rec;
  if (!a.record_path.empty()) {
    try {
      rec = std::make_unique<out::AtomicFile>(a.record_path, ".partial");
      rec->Write("sample,i_a,i_b,i_c,v_pcc_a,v_pcc_b,v_pcc_c,v_grid_a,v_grid_b,v_grid_c,v_dc,status,latched,"
                 "u_a,u_b,u_c,gates,cmd_ok,cmd_a,cmd_b,cmd_c,cmd_gate\n");
    } catch (const out::WriteError& e) {
      std::fprintf(stderr, "svoc-board-emu: --record %s\n", e.what());
      return 2;
    }
  }
  sim::InstallStopSignals();
  board::BoardEmulatorConfig ec;
  ec.logic.sample_period_s = ts_s;
  ec.command_wait_ns = static_cast<std::int64_t>(a.wait_ms * 1e6);
  if (ep.splant) {
    ec.before_sample = &EmuPlant::Before;
    ec.before_sample_ctx = &ep.hook;
  }
  std::string err;
  auto run = [&](board::BoardTransport& link, const auto& decode_stats) {
    board::BoardEmulator emu(ep.plant(), link, ec);
    if (!emu.Open(&err)) {
      std::fprintf(stderr, "svoc-board-emu: %s\n", err.c_str());
      return 1;
    }
    int rc = 0;
    long long k = 0;
    try {
      for (; (samples == 0 || k < samples) && sim::StopSignal().load(std::memory_order_relaxed) == 0; ++k) {
        if (emu.RunSample() != plant::StepStatus::kOk) rc = 1;
        if (rec) RecordRow(*rec, k, emu);
      }
      if (rec) rec->Commit();
    } catch (const out::WriteError& e) {
      std::fprintf(stderr, "svoc-board-emu: --record %s: nothing was kept\n", e.what());
      rc = 1;
    }
    rc = InterruptedRc(rc, k);
    const auto& s = emu.logic().stats();
    std::printf("svoc-board-emu: %llu samples, %llu commands ok, %llu late, %llu missed, %llu rejected frames, "
                "%llu trips, latched %d\n",
                static_cast<unsigned long long>(emu.stats().samples), static_cast<unsigned long long>(s.commands_ok),
                static_cast<unsigned long long>(s.commands_late), static_cast<unsigned long long>(s.missed),
                static_cast<unsigned long long>(s.frames_rejected), static_cast<unsigned long long>(s.trips),
                emu.logic().latched() ? 1 : 0);
    PrintDecoder(decode_stats);
    return rc;
  };
  if (!a.can_if.empty()) {
    board::CanBoardLink link({a.can_if, a.variant == "fd" ? board::Variant::kFd : board::Variant::kClassic});
    return run(link, link.decode_stats());
  }
  board::SerialBoardLink link({a.serial_dev, a.serial_fd, a.baud});
  return run(link, link.decode_stats());
}

int RunSplit(const Args& a, const svoc::app::ParameterTable& t, long long samples, EmuPlant& ep) {
  using namespace svoc;
  board::SplitEmuSetup su;
  std::string err;
  if (!board::MakeSplitEmuSetup(t, a.link, a.wait_ms, &su, &err)) {
    std::fprintf(stderr, "svoc-board-emu: %s\n", err.c_str());
    return 2;
  }
  board::CanSplitLink link(a.can_if, su.link.bus.kind == board::LinkKind::kFd);
  if (!link.Open(&err)) {
    std::fprintf(stderr, "svoc-board-emu: %s\n", err.c_str());
    return 1;
  }
  std::printf("svoc-board-emu: %s\n", board::DescribeSplitSetup(su).c_str());
  sim::InstallStopSignals();
  board::SplitBoardEmulator emu(ep.plant(), link, su.emu);
  int rc = 0;
  long long k = 0;
  for (; (samples == 0 || k < samples) && sim::StopSignal().load(std::memory_order_relaxed) == 0; ++k) {
    if (ep.splant) EmuPlant::Before(&ep.hook, static_cast<std::uint64_t>(k));
    if (emu.RunSample() != plant::StepStatus::kOk) rc = 1;
  }
  rc = InterruptedRc(rc, k);
  const auto& s = emu.stats();
  const auto& c = emu.board().decoder().counters();
  const auto& core = emu.board().core();
  std::printf("svoc-board-emu: split %llu samples, %llu references, %llu rejected, %llu waits timed out, "
              "%llu stale samples, %llu heartbeats (%llu of another mode), %llu tx dropped, latched %d\n",
              static_cast<unsigned long long>(s.samples), static_cast<unsigned long long>(c.references),
              static_cast<unsigned long long>(c.rejected()), static_cast<unsigned long long>(s.waits_timed_out),
              static_cast<unsigned long long>(emu.board().split().stale_samples()),
              static_cast<unsigned long long>(s.heartbeats_rx), static_cast<unsigned long long>(s.heartbeats_wrong_mode),
              static_cast<unsigned long long>(link.tx_dropped()), core.latched() ? 1 : 0);
  if (s.waits_timed_out > 0 && rc == 0) {
    std::fprintf(stderr, "svoc-board-emu: split: %llu references did not arrive within --wait-ms\n",
                 static_cast<unsigned long long>(s.waits_timed_out));
    rc = 1;
  }
  return rc;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace svoc;
  Args a;
  if (const int rc = ParseArgs(argc, argv, &a); rc >= 0) return rc;
  app::ParameterTable t;
  try {
    t = app::LoadParameterTable(a.config_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "svoc-board-emu: %s\n", e.what());
    return 2;
  }
  long long samples = a.samples;
  EmuPlant ep;
  if (!MakePlant(a, t, t.plant, &samples, &ep)) return 2;
  if (a.mode == "split") return RunSplit(a, t, samples, ep);
  return RunPerSample(a, t.plant.params.ts_s, samples, ep);
}
