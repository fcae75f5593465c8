#include "app/sim_config.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cstdint>

#include "config/controller_config.hpp"
#include "control/controller.hpp"

extern char** environ;

namespace svoc::app {

SimConfig LoadSimConfig(const std::string& path) {
  const toml::table root = config::ParseFile(path);
  config::TableReader r(root, path);
  SimConfig c;
  config::TableReader ct = r.Table("controller");
  c.cp = config::LoadControllerParams(ct);
  config::TableReader pt = r.Table("plant");
  c.pc = plant::LoadPlantConfig(pt);
  for (const char* other : {"rt", "hil", "security"}) {  // svoc-rt's and svoc-plant's tables
    if (r.Has(other)) r.Table(other);
  }
  r.Finish();
  return c;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> out;
  for (int k = 0; k < 256; ++k) {
    const std::string n = control::ControllerKindName(static_cast<control::ControllerKind>(k));
    if (n == "?") break;
    out.push_back(n);
  }
  return out;
}

bool RunProgram(const std::vector<std::string>& args) {
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (argv[0] == nullptr || posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace svoc::app
