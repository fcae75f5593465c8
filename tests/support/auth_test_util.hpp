// A throw-away command-authentication key for tests that run svoc-rt / svoc-plant / svoc-fault:
// written into the test's own directory (mode 0600) and exported as $SVOC_KEY_FILE, so the spawned
// processes and the in-process svoc-fault all use it (docs/HIL.md "Security").
#pragma once

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "rt_app/security/auth.hpp"

namespace svoc::test {

inline std::shared_ptr<const security::Key> UseTestKey(const std::string& dir) {
  const std::string path = dir + "/ops.key";
  std::filesystem::remove(path);
  security::WriteKeyFile(path);
  ::setenv("SVOC_KEY_FILE", path.c_str(), 1);
  return std::make_shared<const security::Key>(security::LoadKeyFile(path));
}

}  // namespace svoc::test
