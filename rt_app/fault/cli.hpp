// svoc-fault's command line (docs/FAULT_TOOL.md). RunCli is the whole program; main() only forwards.
// Exit codes: 0 ok; 1 target / communication error; 2 bad input or limit violation (nothing sent).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace svoc::fault {

// `args` excludes the program name. Output goes to `out` (results, progress, dry-run) and `err`
// (errors). `data_dir` holds the default config/ and scenarios/ (svoc-fault passes its data folder,
// config/data_dir.hpp; tests pass the source tree).
int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
           const std::string& data_dir);

}  // namespace svoc::fault
