#include "app/program_util.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include "control/controller.hpp"

extern char** environ;

namespace svoc::app {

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
