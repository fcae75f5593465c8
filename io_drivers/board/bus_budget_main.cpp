// svoc_bus_budget: worst-case bus time, load and the highest exchange rate of a board-link
// configuration (docs/BOARD_PROTOCOL.md sections 6 and 9). Exit status 1 if the configuration is refused.
//   svoc_bus_budget --link fd --nominal 1e6 --data 5e6 --rate 20000 [--max-load 0.8] [--frames split]
//   svoc_bus_budget --split-table [--max-load 0.8]   the split's budget at every standard CAN bit rate
#include <CLI/CLI.hpp>
#include <cstdio>
#include <map>
#include <string>

#include "io_drivers/board/bus_budget.hpp"

namespace {

using svoc::board::BusConfig;
using svoc::board::LinkKind;

// Protocol v2's split frames at the standard bit rates: classic 125k / 250k / 500k / 1M, FD 1/5, 2/8.
void PrintSplitTable(double max_load) {
  struct Rate {
    LinkKind kind;
    double nominal, data;
    const char* name;
  };
  const Rate rates[] = {{LinkKind::kClassic, 125e3, 0.0, "classic 125 kbit/s"},
                        {LinkKind::kClassic, 250e3, 0.0, "classic 250 kbit/s"},
                        {LinkKind::kClassic, 500e3, 0.0, "classic 500 kbit/s"},
                        {LinkKind::kClassic, 1e6, 0.0, "classic 1 Mbit/s"},
                        {LinkKind::kFd, 1e6, 5e6, "FD 1 / 5 Mbit/s"},
                        {LinkKind::kFd, 2e6, 8e6, "FD 2 / 8 Mbit/s"}};
  std::printf("split (protocol v2) bus budget, worst-case stuffing, heartbeats both ways at 100 Hz, max load %.0f %%\n",
              max_load * 100.0);
  std::printf("| link | frames per exchange (board -> ctrl / ctrl -> board) | bus time per exchange | max rate | "
              "highest 20 kHz / N | load there |\n|---|---|---|---|---|---|\n");
  for (const Rate& r : rates) {
    BusConfig cfg;
    cfg.kind = r.kind;
    cfg.nominal_bps = r.nominal;
    cfg.data_bps = r.data > 0.0 ? r.data : r.nominal;
    cfg.max_load = max_load;
    const auto frames = svoc::board::SplitFrames(r.kind);
    const auto b = svoc::board::ComputeBudget(cfg, 0.0, frames);
    const int n = b.min_divider_20k;
    const double fx = n > 0 ? 20000.0 / n : 0.0;
    const auto at = svoc::board::ComputeBudget(cfg, fx, frames);
    std::printf("| %s | %s | %.1f us | %.0f Hz | %s%d = %.1f Hz | %.1f %% |\n", r.name,
                r.kind == LinkKind::kFd ? "48 B / 48 B" : "6 x 8 B / 5 x 8 B", b.exchange_time_s * 1e6, b.max_rate_hz,
                "20 kHz / ", n, fx, at.load * 100.0);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Bus budget of the svoc gate-driver board link"};
  std::string link = "classic", frames = "v1";
  double nominal = 1e6, data = 5e6, rate = 20000.0, max_load = -1.0;
  bool split_table = false;
  app.add_option("--link", link, "classic | fd | serial | vcan")->check(CLI::IsMember({"classic", "fd", "serial", "vcan"}));
  app.add_option("--nominal", nominal, "CAN nominal bit rate (serial: baud), bit/s");
  app.add_option("--data", data, "CAN FD data bit rate, bit/s");
  app.add_option("--rate", rate, "exchange rate, Hz");
  app.add_option("--max-load", max_load, "maximum load 0..1 (default 0.8 CAN, 0.95 serial)");
  app.add_option("--frames", frames, "v1 (per-sample frames) | split (protocol v2's split frames, CAN only)")
      ->check(CLI::IsMember({"v1", "split"}));
  app.add_flag("--split-table", split_table, "print the split's budget at every standard CAN bit rate");
  CLI11_PARSE(app, argc, argv);
  const std::map<std::string, LinkKind> kinds{{"classic", LinkKind::kClassic},
                                              {"fd", LinkKind::kFd},
                                              {"serial", LinkKind::kSerial},
                                              {"vcan", LinkKind::kVcan}};
  BusConfig cfg;
  cfg.kind = kinds.at(link);
  cfg.nominal_bps = nominal;
  cfg.data_bps = data;
  cfg.max_load = max_load >= 0 ? max_load : (cfg.kind == LinkKind::kSerial ? 0.95 : 0.8);
  if (split_table) {
    PrintSplitTable(max_load >= 0 ? max_load : 0.8);
    return 0;
  }
  if (frames == "split" && cfg.kind == LinkKind::kSerial) {
    std::fprintf(stderr, "svoc_bus_budget: --frames split: the split is specified on CAN only (--link classic | fd | vcan)\n");
    return 2;
  }
  const auto r = frames == "split" ? svoc::board::ComputeBudget(cfg, rate, svoc::board::SplitFrames(cfg.kind))
                                   : svoc::board::ComputeBudget(cfg, rate);
  std::printf("%s\n", r.message.c_str());
  return r.ok ? 0 : 1;
}
