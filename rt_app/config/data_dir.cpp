#include "rt_app/config/data_dir.hpp"

#include <algorithm>
#include <system_error>

#ifndef SVOC_BIN_TO_DATA
#error "SVOC_BIN_TO_DATA (bin dir -> data dir, relative) must be defined by the build"
#endif
#ifndef SVOC_BUILD_DIR
#error "SVOC_BUILD_DIR must be defined by the build"
#endif
#ifndef SVOC_DATA_SUBDIR
#error "SVOC_DATA_SUBDIR (the data dir below the prefix) must be defined by the build"
#endif
#ifndef SVOC_SOURCE_DIR
#error "SVOC_SOURCE_DIR must be defined by the build"
#endif

namespace svoc::app {
namespace fs = std::filesystem;

namespace {

// True if p is inside dir (both made canonical where they exist).
bool IsInside(const fs::path& p, const fs::path& dir) {
  std::error_code ec;
  const fs::path cp = fs::weakly_canonical(p, ec);
  if (ec) return false;
  const fs::path cd = fs::weakly_canonical(dir, ec);
  if (ec || cd.empty()) return false;
  const auto [d_end, p_it] = std::mismatch(cd.begin(), cd.end(), cp.begin(), cp.end());
  (void)p_it;
  return d_end == cd.end();
}

}  // namespace

DataDir ResolveDataDir(const fs::path& exe, const std::string& bin_to_data, const std::string& build_dir,
                       const std::string& source_dir) {
  std::error_code ec;
  const fs::path installed = (exe.parent_path() / bin_to_data).lexically_normal();
  if (fs::is_regular_file(installed / "config" / "svoc.toml", ec)) return {installed.string(), "installed"};
  if (!build_dir.empty() && IsInside(exe, build_dir)) return {source_dir, "build tree"};
  return {installed.string(), "not found"};
}

const DataDir& ProgramDataDir() {
  static const DataDir d = [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) return DataDir{SVOC_BIN_TO_DATA, "not found"};
    return ResolveDataDir(exe, SVOC_BIN_TO_DATA, SVOC_BUILD_DIR, SVOC_SOURCE_DIR);
  }();
  return d;
}

std::string DataPath(const std::string& rel) { return ProgramDataDir().path + "/" + rel; }

std::string DataDirHelp() {
  const DataDir& d = ProgramDataDir();
  return "Data folder (default config/svoc.toml, scenarios/, scripts/): " + d.path + " (" + d.how +
         "; installed: <prefix>/" SVOC_DATA_SUBDIR " beside bin/, from the build tree: the source tree)";
}

}  // namespace svoc::app
