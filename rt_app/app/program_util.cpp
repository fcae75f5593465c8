#include "rt_app/app/program_util.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include "rt_app/common/names.hpp"

extern char** environ;

namespace svoc::app {

std::vector<std::string> ControllerNames() { return {names::kControllers.begin(), names::kControllers.end()}; }

std::vector<std::string> SolverNames() { return {names::kSolvers.begin(), names::kSolvers.end()}; }

std::string NamesListing() {
  std::string out = "controllers";
  for (auto n : names::kControllers) out.append(" ").append(n);
  out += "\nsolvers";
  for (auto n : names::kSolvers) out.append(" ").append(n);
  out += "\n";
  // Trip-cause names have spaces: one line each, "trip_cause <code> <name to the end of the line>".
  for (std::size_t k = 0; k < names::kTripCauses.size(); ++k)
    out.append("trip_cause ").append(std::to_string(k)).append(" ").append(names::kTripCauses[k]).append("\n");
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
