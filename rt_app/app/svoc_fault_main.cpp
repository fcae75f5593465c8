// svoc-fault: grid-event injection from the command line (docs/FAULT_TOOL.md).
#include <csignal>
#include <iostream>
#include <string>
#include <vector>

#include "rt_app/config/data_dir.hpp"
#include "rt_app/fault/cli.hpp"
#include "rt_app/fault/target.hpp"

namespace {
extern "C" void OnInterrupt(int sig) {
  svoc::fault::InterruptSignal().store(sig);
  svoc::fault::InterruptFlag().store(true);
}
}  // namespace

int main(int argc, char** argv) {
  // Ctrl-C, `timeout` / systemctl stop (SIGTERM), a closed terminal or dropped ssh (SIGHUP), Ctrl-backslash
  // (SIGQUIT): a running plan stops and the SCPI target restores nominal, with the message saying so.
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) std::signal(sig, OnInterrupt);
  std::signal(SIGPIPE, SIG_IGN);   // a dropped connection is an error, not a kill
  std::vector<std::string> args(argv + 1, argv + argc);
  return svoc::fault::RunCli(args, std::cout, std::cerr, svoc::app::ProgramDataDir().path);
}
