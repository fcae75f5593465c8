// svoc-board-emu: the gate-driver board emulator on SocketCAN or a serial line, driving the virtual
// plant of config/svoc.toml [plant], lock-step with the controller (docs/BOARD_PROTOCOL.md).
//   svoc-board-emu --can vcan0 --variant fd --samples 20000
//   svoc-board-emu --serial /dev/ttyUSB1 --baud 5000000
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "can_board_emulator.hpp"
#include "config/config_reader.hpp"
#include "model/plant_config.hpp"
#include "serial_board_emulator.hpp"

int main(int argc, char** argv) {
  using namespace svoc;
  CLI::App cli{"svoc-board-emu: gate-driver board emulator (SocketCAN or serial) driving the virtual plant"};
  std::string config_path = "config/svoc.toml", can_if, serial_dev, variant = "fd";
  std::uint32_t baud = 5000000;
  long long samples = 0;
  double wait_ms = 1000.0;
  cli.add_option("--config", config_path, "parameter table ([plant] is used)");
  auto* o_can = cli.add_option("--can", can_if, "SocketCAN interface, e.g. vcan0");
  cli.add_option("--serial", serial_dev, "serial device")->excludes(o_can);
  cli.add_option("--variant", variant, "CAN variant: classic | fd")->check(CLI::IsMember({"classic", "fd"}));
  cli.add_option("--baud", baud, "serial baud rate (non-standard rates via BOTHER)");
  cli.add_option("--samples", samples, "samples to run (0 = until interrupted)");
  cli.add_option("--wait-ms", wait_ms, "lock-step wait for each command, ms");
  CLI11_PARSE(cli, argc, argv);
  if (can_if.empty() == serial_dev.empty()) {
    std::fprintf(stderr, "svoc-board-emu: give exactly one of --can or --serial\n");
    return 2;
  }
  plant::PlantConfig pc;
  try {
    const toml::table root = config::ParseFile(config_path);
    config::TableReader r(root, config_path);
    config::TableReader pt = r.Table("plant");
    pc = plant::LoadPlantConfig(pt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "svoc-board-emu: %s\n", e.what());
    return 2;
  }
  plant::Plant plant(pc.params, pc.solver);
  board::BoardLogicConfig lc;
  lc.sample_period_s = pc.params.ts_s;
  const auto wait_ns = static_cast<std::int64_t>(wait_ms * 1e6);
  std::string err;
  auto run = [&](auto& emu) {
    if (!emu.Open(&err)) {
      std::fprintf(stderr, "svoc-board-emu: %s\n", err.c_str());
      return 1;
    }
    for (long long k = 0; samples == 0 || k < samples; ++k) emu.RunSample();
    const auto& s = emu.logic().stats();
    std::printf("svoc-board-emu: %llu samples, %llu commands ok, %llu late, %llu missed, %llu rejected frames, "
                "%llu trips, latched %d\n",
                static_cast<unsigned long long>(emu.stats().samples), static_cast<unsigned long long>(s.commands_ok),
                static_cast<unsigned long long>(s.commands_late), static_cast<unsigned long long>(s.missed),
                static_cast<unsigned long long>(s.frames_rejected), static_cast<unsigned long long>(s.trips),
                emu.logic().latched() ? 1 : 0);
    return 0;
  };
  if (!can_if.empty()) {
    board::CanBoardEmulatorConfig c;
    c.ifname = can_if;
    c.variant = variant == "fd" ? board::Variant::kFd : board::Variant::kClassic;
    c.command_wait_ns = wait_ns;
    c.logic = lc;
    board::CanBoardEmulator emu(plant, c);
    return run(emu);
  }
  board::SerialBoardEmulatorConfig c;
  c.device = serial_dev;
  c.baud = baud;
  c.command_wait_ns = wait_ns;
  c.logic = lc;
  board::SerialBoardEmulator emu(plant, c);
  return run(emu);
}
