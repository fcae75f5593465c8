// svoc_bus_budget: worst-case bus time, load and the highest exchange rate of a board-link
// configuration (docs/BOARD_PROTOCOL.md section 6). Exit status 1 if the configuration is refused.
//   svoc_bus_budget --link fd --nominal 1e6 --data 5e6 --rate 20000 [--max-load 0.8]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <map>
#include <string>

#include "io_drivers/board/bus_budget.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Bus budget of the svoc gate-driver board link"};
  std::string link = "classic";
  double nominal = 1e6, data = 5e6, rate = 20000.0, max_load = -1.0;
  app.add_option("--link", link, "classic | fd | serial | vcan")->check(CLI::IsMember({"classic", "fd", "serial", "vcan"}));
  app.add_option("--nominal", nominal, "CAN nominal bit rate (serial: baud), bit/s");
  app.add_option("--data", data, "CAN FD data bit rate, bit/s");
  app.add_option("--rate", rate, "exchange rate, Hz");
  app.add_option("--max-load", max_load, "maximum load 0..1 (default 0.8 CAN, 0.95 serial)");
  CLI11_PARSE(app, argc, argv);
  const std::map<std::string, svoc::board::LinkKind> kinds{{"classic", svoc::board::LinkKind::kClassic},
                                                           {"fd", svoc::board::LinkKind::kFd},
                                                           {"serial", svoc::board::LinkKind::kSerial},
                                                           {"vcan", svoc::board::LinkKind::kVcan}};
  svoc::board::BusConfig cfg;
  cfg.kind = kinds.at(link);
  cfg.nominal_bps = nominal;
  cfg.data_bps = data;
  cfg.max_load = max_load >= 0 ? max_load : (cfg.kind == svoc::board::LinkKind::kSerial ? 0.95 : 0.8);
  const auto r = svoc::board::ComputeBudget(cfg, rate);
  std::printf("%s\n", r.message.c_str());
  return r.ok ? 0 : 1;
}
