// The data-folder lookup (rt_app/config/data_dir.hpp) on temporary trees: installed beside bin/, the build
// tree's source tree, and neither.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "rt_app/config/data_dir.hpp"

namespace svoc::app {
namespace {
namespace fs = std::filesystem;

class DataDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("svoc_data_dir_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path Touch(const fs::path& rel) {
    const fs::path p = root_ / rel;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << "x\n";
    return p;
  }
  fs::path root_;
};

TEST_F(DataDirTest, InstalledProgramFindsTheDataBesideItsBinFolder) {
  const fs::path exe = Touch("prefix/bin/svoc-sim");
  Touch("prefix/share/svoc-hil/config/svoc.toml");
  const DataDir d = ResolveDataDir(exe, "../share/svoc-hil", (root_ / "build").string(), "/src");
  EXPECT_EQ(d.how, "installed");
  EXPECT_EQ(d.path, (root_ / "prefix/share/svoc-hil").string());
}

TEST_F(DataDirTest, BuildTreeProgramUsesTheSourceTree) {
  const fs::path exe = Touch("build/rt_app/app/svoc-sim");
  const DataDir d = ResolveDataDir(exe, "../share/svoc-hil", (root_ / "build").string(), "/src");
  EXPECT_EQ(d.how, "build tree");
  EXPECT_EQ(d.path, "/src");
}

TEST_F(DataDirTest, PrefixInsideTheBuildTreeIsStillAnInstall) {
  const fs::path exe = Touch("build/stage/bin/svoc-sim");
  Touch("build/stage/share/svoc-hil/config/svoc.toml");
  const DataDir d = ResolveDataDir(exe, "../share/svoc-hil", (root_ / "build").string(), "/src");
  EXPECT_EQ(d.how, "installed");
  EXPECT_EQ(d.path, (root_ / "build/stage/share/svoc-hil").string());
}

TEST_F(DataDirTest, InstalledTreeWithoutItsDataNeverFallsBackToTheSourceTree) {
  const fs::path exe = Touch("prefix/bin/svoc-sim");
  const DataDir d = ResolveDataDir(exe, "../share/svoc-hil", (root_ / "build").string(), "/src");
  EXPECT_EQ(d.how, "not found");
  EXPECT_EQ(d.path, (root_ / "prefix/share/svoc-hil").string());  // where it was expected, for the error
}

TEST_F(DataDirTest, SiblingFolderNamedLikeTheBuildTreeIsNotTheBuildTree) {
  const fs::path exe = Touch("build2/svoc-sim");  // "build" is a string prefix of "build2", not a parent
  const DataDir d = ResolveDataDir(exe, "../share/svoc-hil", (root_ / "build").string(), "/src");
  EXPECT_EQ(d.how, "not found");
}

}  // namespace
}  // namespace svoc::app
