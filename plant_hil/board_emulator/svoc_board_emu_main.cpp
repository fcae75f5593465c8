// svoc-board-emu: the gate-driver board emulator on SocketCAN or a serial line, driving the virtual
// plant of config/svoc.toml [plant], lock-step with the controller (docs/BOARD_PROTOCOL.md).
//   svoc-board-emu --can vcan0 --variant fd --samples 20000
//   svoc-board-emu --serial /dev/ttyUSB1 --baud 5000000
//   svoc-board-emu --can vcan0 --scenario scenarios/paper/fig11_fault_a_0p1.toml --record board.csv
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
}  // namespace

int main(int argc, char** argv) {
  using namespace svoc;
  CLI::App cli{"svoc-board-emu: gate-driver board emulator (SocketCAN or serial) driving the virtual plant"};
  cli.footer(app::DataDirHelp());
  std::string config_path = app::DataPath("config/svoc.toml"), can_if, serial_dev, variant = "fd";
  std::uint32_t baud = 5000000;
  long long samples = 0;
  double wait_ms = 1000.0;
  std::string scenario_path, record_path, solver;
  int serial_fd = -1;
  cli.add_option("--config", config_path, "parameter table ([plant] is used)")->check(CLI::ExistingFile)->capture_default_str();
  auto* o_can = cli.add_option("--can", can_if, "SocketCAN interface, e.g. vcan0");
  auto* o_ser = cli.add_option("--serial", serial_dev, "serial device")->excludes(o_can);
  cli.add_option("--serial-fd", serial_fd, "serial: use this inherited open tty fd (e.g. a pty master)")
      ->excludes(o_can)->excludes(o_ser);
  cli.add_option("-s,--scenario", scenario_path, "scenario: load, pre-roll, grid events by sample; --samples defaults to its length")
      ->check(CLI::ExistingFile);
  cli.add_option("--solver", solver, "plant solver (default: [plant] solver)")->check(CLI::IsMember({"arkode", "exact"}));
  cli.add_option("--record", record_path, "write a CSV per sample: measurement sent, status, reference and gates applied");
  cli.add_option("--variant", variant, "CAN variant: classic | fd")->check(CLI::IsMember({"classic", "fd"}));
  cli.add_option("--baud", baud, "serial baud rate (non-standard rates via BOTHER)");
  cli.add_option("--samples", samples, "samples to run (0 = until interrupted)")->check(CLI::Range(0.0, 4.611686018427388e18));
  cli.add_option("--wait-ms", wait_ms, "lock-step wait for each command, ms");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {  // bad arguments: exit 2 (CLI11_PARSE would return its own codes)
    const int rc = cli.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (serial_fd >= 0) serial_dev = "fd:" + std::to_string(serial_fd);
  if (can_if.empty() == serial_dev.empty()) {
    std::fprintf(stderr, "svoc-board-emu: give exactly one of --can, --serial or --serial-fd\n");
    return 2;
  }
  plant::PlantConfig pc;
  control::ControllerParams cp;
  try {
    const app::ParameterTable t = app::LoadParameterTable(config_path);
    pc = t.plant;
    cp = t.controller;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "svoc-board-emu: %s\n", e.what());
    return 2;
  }
  if (!solver.empty()) pc.solver.kind = solver == "exact" ? plant::PlantSolverKind::kExact : plant::PlantSolverKind::kArkode;
  // The plant: the configured one, or the scenario's (sim::ScenarioPlant: load, pre-roll, grid events).
  sim::Scenario sc;
  std::unique_ptr<sim::ScenarioPlant> splant;
  std::unique_ptr<plant::Plant> bare;
  struct GridHook {
    std::optional<sim::GridEventPlayer> player;
    plant::Plant* plant = nullptr;
    double ts_s = 0.0;
  } hook;
  if (!scenario_path.empty()) {
    try {
      sc = sim::LoadScenario(scenario_path, cp);
      sim::RefuseMicrogrid(sc, "svoc-board-emu");
      splant = std::make_unique<sim::ScenarioPlant>(sc, pc.params, pc.solver.kind);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "svoc-board-emu: %s\n", e.what());
      return 2;
    }
    hook.player.emplace(sc);
    hook.plant = &splant->plant();
    hook.ts_s = pc.params.ts_s;
    if (samples == 0) samples = std::llround(sc.duration_s / pc.params.ts_s);
  } else {
    bare = std::make_unique<plant::Plant>(pc.params, pc.solver);
  }
  plant::Plant& plant = splant ? splant->plant() : *bare;
  auto before = [](void* ctx, std::uint64_t k) noexcept {
    auto* h = static_cast<GridHook*>(ctx);
    h->player->Apply(static_cast<double>(k) * h->ts_s, h->plant->grid());
  };
  // The record is written whole or not at all (output/output_set.hpp): it grows as record.partial
  // while the run goes on and is renamed to its name when the run ends (also on SIGINT / SIGTERM /
  // SIGHUP: the rows up to the last whole sample); a write error is exit 1 naming the file.
  std::unique_ptr<out::AtomicFile> rec;
  if (!record_path.empty()) {
    try {
      rec = std::make_unique<out::AtomicFile>(record_path, ".partial");
      rec->Write("sample,i_a,i_b,i_c,v_pcc_a,v_pcc_b,v_pcc_c,v_grid_a,v_grid_b,v_grid_c,v_dc,status,latched,"
                 "u_a,u_b,u_c,gates,cmd_ok,cmd_a,cmd_b,cmd_c,cmd_gate\n");
    } catch (const out::WriteError& e) {
      std::fprintf(stderr, "svoc-board-emu: --record %s\n", e.what());
      return 2;
    }
  }
  sim::InstallStopSignals();
  board::BoardEmulatorConfig ec;
  ec.logic.sample_period_s = pc.params.ts_s;
  ec.command_wait_ns = static_cast<std::int64_t>(wait_ms * 1e6);
  if (splant) {
    ec.before_sample = before;
    ec.before_sample_ctx = &hook;
  }
  std::string err;
  auto run = [&](board::BoardTransport& link, const auto& decode_stats) {
    board::BoardEmulator emu(plant, link, ec);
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
    if (const int sig = sim::StopSignal().load(); sig != 0) {
      std::fprintf(stderr, "svoc-board-emu: interrupted by %s after %lld samples\n", sim::SignalName(sig), k);
      rc = 128 + sig;
    }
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
  if (!can_if.empty()) {
    board::CanBoardLink link({can_if, variant == "fd" ? board::Variant::kFd : board::Variant::kClassic});
    return run(link, link.decode_stats());
  }
  board::SerialBoardLink link({serial_dev, serial_fd, baud});
  return run(link, link.decode_stats());
}
