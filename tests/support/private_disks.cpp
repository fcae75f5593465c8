#include "tests/support/private_disks.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace svoc::test {
namespace {

PrivateDisks g_disks;
std::string g_root;

bool WriteFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  f.close();
  return static_cast<bool>(f);
}

}  // namespace

bool EnterPrivateDisks(std::size_t small_bytes, PrivateDisks* out, std::string* error) {
  const uid_t uid = geteuid();
  const gid_t gid = getegid();
  if (unshare(CLONE_NEWUSER | CLONE_NEWNS) != 0) {
    *error = std::string("unshare(CLONE_NEWUSER | CLONE_NEWNS): ") + std::strerror(errno) +
             " (unprivileged user namespaces are needed: sysctl kernel.unprivileged_userns_clone=1)";
    return false;
  }
  WriteFile("/proc/self/setgroups", "deny");
  if (!WriteFile("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1\n") ||
      !WriteFile("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1\n")) {
    *error = "cannot write the user namespace's uid / gid map";
    return false;
  }
  if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
    *error = std::string("mount --make-rprivate /: ") + std::strerror(errno);
    return false;
  }
  g_root = std::filesystem::temp_directory_path().string() + "/svoc_disks_" + std::to_string(getpid());
  out->small = g_root + "/small";
  out->readonly = g_root + "/readonly";
  std::filesystem::create_directories(out->small);
  std::filesystem::create_directories(out->readonly);
  const std::string opt = "size=" + std::to_string(small_bytes) + ",mode=0777";
  if (mount("svoc-small", out->small.c_str(), "tmpfs", 0, opt.c_str()) != 0 ||
      mount("svoc-ro", out->readonly.c_str(), "tmpfs", 0, "size=64k,mode=0777") != 0) {
    *error = std::string("mount tmpfs: ") + std::strerror(errno);
    return false;
  }
  // Something to find in the read-only one, then read-only.
  WriteFile(out->readonly + "/existing.txt", "x\n");
  if (mount(nullptr, out->readonly.c_str(), nullptr, MS_REMOUNT | MS_RDONLY, nullptr) != 0) {
    *error = std::string("remount read-only: ") + std::strerror(errno);
    return false;
  }
  return true;
}

void ClearDisk(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) std::filesystem::remove_all(e.path(), ec);
}

const PrivateDisks& Disks() { return g_disks; }

void PrivateDisksEnvironment::SetUp() {
  std::string err;
  ASSERT_TRUE(EnterPrivateDisks(small_bytes_, &g_disks, &err)) << err;
}

void PrivateDisksEnvironment::TearDown() {
  if (g_root.empty()) return;
  umount2(g_disks.small.c_str(), MNT_DETACH);
  umount2(g_disks.readonly.c_str(), MNT_DETACH);
  std::error_code ec;
  std::filesystem::remove_all(g_root, ec);
}

}  // namespace svoc::test
