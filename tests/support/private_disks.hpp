// Small and read-only file systems for the data-integrity tests, without root: the test process
// enters its own user + mount namespace (what `unshare -rm` does) and mounts two tmpfs that only it
// and its children see: `small` (full after `small_bytes`: every write past it fails with ENOSPC)
// and `readonly` (every write fails with EROFS). Call before any thread starts: the global test
// environment below does it once per test binary, from RUN_ALL_TESTS.
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <string>

namespace svoc::test {

struct PrivateDisks {
  std::string small, readonly;
};

// False (with the reason) if the kernel refuses unprivileged user namespaces.
bool EnterPrivateDisks(std::size_t small_bytes, PrivateDisks* out, std::string* error);
// Empties the small disk again (between tests).
void ClearDisk(const std::string& dir);

// The disks of this test binary (mounted by PrivateDisksEnvironment).
const PrivateDisks& Disks();

class PrivateDisksEnvironment : public ::testing::Environment {
 public:
  explicit PrivateDisksEnvironment(std::size_t small_bytes) : small_bytes_(small_bytes) {}
  void SetUp() override;
  void TearDown() override;

 private:
  std::size_t small_bytes_;
};

}  // namespace svoc::test
