// Where the programs find the files the project ships (config/, scenarios/, scripts/, the board DBC):
// the data folder.
//   * Installed (cmake --install): <prefix>/share/svoc-hil, found relative to the running executable
//     (<prefix>/bin/../share/svoc-hil), so an installed tree works wherever it is copied or moved.
//   * Run from the build tree: the source tree the build was configured from.
// Nothing else is searched: an installed program never reads the source tree, and a program that finds
// neither names the folder it expected (loading its config then fails with that path, exit 2).
// Start-up code only (filesystem calls); NOT real-time safe.
#pragma once

#include <filesystem>
#include <string>

namespace svoc::app {

struct DataDir {
  std::string path;  // the folder (absolute), or where an installed one was expected
  std::string how;   // "installed", "build tree" or "not found"
};

// The lookup itself, given the executable's path: <exe dir>/<bin_to_data> if it holds
// config/svoc.toml (installed), else source_dir if the executable lies inside build_dir (build tree),
// else not found. Pure apart from the existence checks (testable with a temporary tree).
DataDir ResolveDataDir(const std::filesystem::path& exe, const std::string& bin_to_data, const std::string& build_dir,
                       const std::string& source_dir);

// This program's data folder (from /proc/self/exe and the build's install layout), resolved once.
const DataDir& ProgramDataDir();

// ProgramDataDir().path + "/" + rel, e.g. DataPath("config/svoc.toml").
std::string DataPath(const std::string& rel);

// For the --help footers: which data folder the defaults come from and how it was found.
std::string DataDirHelp();

}  // namespace svoc::app
