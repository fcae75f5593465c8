// Result files written whole or not at all (rt_app/output/output_set.hpp), on a real full disk (a
// 256 KiB tmpfs) and a read-only one, in this test's private mount namespace (no root needed).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rt_app/output/output_set.hpp"
#include "tests/support/private_disks.hpp"

namespace svoc::test {
namespace {

namespace fs = std::filesystem;
[[maybe_unused]] const ::testing::Environment* const kDisks = ::testing::AddGlobalTestEnvironment(new PrivateDisksEnvironment(256 * 1024));

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> Names(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

class OutputSetTest : public ::testing::Test {
 protected:
  void SetUp() override { ClearDisk(Disks().small); }
  const std::string& small() const { return Disks().small; }
};

TEST_F(OutputSetTest, AFileThatDoesNotFitIsAnErrorNamingItAndErrnoAndLeavesNothing) {
  const std::string path = small() + "/big.csv";
  std::string row(1000, 'x');
  row += '\n';
  try {
    out::AtomicFile f(path);
    for (int i = 0; i < 1000; ++i) f.Write(row);  // 1 MB into 256 KiB
    f.Commit();
    FAIL() << "a 1 MB file fitted a 256 KiB disk";
  } catch (const out::WriteError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find(std::strerror(ENOSPC)), std::string::npos) << m;
  }
  EXPECT_TRUE(Names(small()).empty()) << "a half-written file (or its temporary) was left behind";
}

TEST_F(OutputSetTest, AFileIsOnlyVisibleUnderItsNameOnceWhole) {
  const std::string path = small() + "/m.json";
  {
    out::AtomicFile f(path);
    f.Printf("{\"a\": %d}\n", 1);
    EXPECT_FALSE(fs::exists(path));
    f.Commit();
  }
  EXPECT_EQ(Slurp(path), "{\"a\": 1}\n");
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  {
    out::AtomicFile f(path);  // not committed: the old file stays, no temporary is left
    f.Write("{\"a\": 2}");
  }
  EXPECT_EQ(Slurp(path), "{\"a\": 1}\n");
  EXPECT_EQ(Names(small()), std::vector<std::string>{"m.json"});
}

TEST_F(OutputSetTest, ACommittedSetReplacesThePreviousOneWholeAndKeepsFilesItDoesNotOwn) {
  const std::string dir = small() + "/run";
  fs::create_directories(dir);
  for (const char* n : {"metrics.json", "timeseries.csv", "power.png"}) std::ofstream(dir + "/" + n) << "old " << n;
  std::ofstream(dir + "/rt.lcmlog") << "the operator's log";
  {
    out::OutputSet set(dir, {"timeseries.csv", "metrics.json", "power.png"}, "metrics.json");
    out::WriteWholeFile(set.Path("timeseries.csv"), "new csv");
    out::WriteWholeFile(set.Path("metrics.json"), "new metrics");
    // Nothing visible until the commit.
    EXPECT_EQ(Slurp(dir + "/metrics.json"), "old metrics.json");
    set.Commit();
  }
  EXPECT_EQ(Slurp(dir + "/timeseries.csv"), "new csv");
  EXPECT_EQ(Slurp(dir + "/metrics.json"), "new metrics");
  EXPECT_FALSE(fs::exists(dir + "/power.png")) << "a stale file of the previous run was kept";
  EXPECT_EQ(Slurp(dir + "/rt.lcmlog"), "the operator's log");
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"metrics.json", "rt.lcmlog", "timeseries.csv"}));
}

TEST_F(OutputSetTest, ASetThatIsNotCommittedLeavesTheFolderAsItWas) {
  const std::string dir = small() + "/run";
  fs::create_directories(dir);
  std::ofstream(dir + "/metrics.json") << "old";
  {
    out::OutputSet set(dir, {"timeseries.csv", "metrics.json"}, "metrics.json");
    out::WriteWholeFile(set.Path("timeseries.csv"), "half");
  }
  EXPECT_EQ(Names(dir), std::vector<std::string>{"metrics.json"});
  EXPECT_EQ(Slurp(dir + "/metrics.json"), "old");
}

TEST_F(OutputSetTest, AnUncreatableFolderIsAFolderErrorWithTheReason) {
  std::ofstream(small() + "/afile") << "x";
  auto reason = [](const std::string& dir) {
    try {
      out::OutputSet set(dir, {"metrics.json"}, "metrics.json");
    } catch (const out::FolderError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string under_file = reason(small() + "/afile/sub");
  EXPECT_NE(under_file.find("afile/sub: cannot create the output folder: Not a directory"), std::string::npos) << under_file;
  const std::string is_file = reason(small() + "/afile");
  EXPECT_NE(is_file.find("cannot create the output folder"), std::string::npos) << is_file;
  const std::string ro = reason(Disks().readonly + "/out");
  EXPECT_NE(ro.find(std::strerror(EROFS)), std::string::npos) << ro;
  const std::string ro_existing = reason(Disks().readonly);  // exists, but nothing can be written in it
  EXPECT_NE(ro_existing.find("cannot write in the output folder: " + std::string(std::strerror(EROFS))), std::string::npos)
      << ro_existing;
}

TEST_F(OutputSetTest, AStagingFolderOfADeadRunIsRemovedByTheNextSetNeverOneOfALiveRunOrAForeignOne) {
  const std::string dir = small() + "/run";
  // A run in another process: alive while it waits on the pipe, then killed without cleaning up.
  int ready[2], hold[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(hold), 0);
  const pid_t child = fork();
  if (child == 0) {
    out::OutputSet set(dir, {"metrics.json"}, "metrics.json");
    const std::string path = set.staging();
    (void)!write(ready[1], path.c_str(), path.size());
    char c;
    (void)!read(hold[0], &c, 1);  // blocks until killed
    _exit(0);
  }
  char buf[4096] = {};
  ASSERT_GT(read(ready[0], buf, sizeof buf - 1), 0);
  const std::string theirs = buf;
  fs::create_directories(dir + "/.staging-foreign");  // no lock file: not a set's (or one being made)
  {
    out::OutputSet live(dir, {"metrics.json"}, "metrics.json");
    EXPECT_TRUE(live.removed_stale().empty());
    EXPECT_TRUE(fs::is_directory(theirs)) << "the staging folder of a live run was removed";
  }
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  ASSERT_TRUE(fs::is_directory(theirs)) << "a killed run leaves its staging folder";
  out::OutputSet next(dir, {"metrics.json"}, "metrics.json");
  EXPECT_EQ(next.removed_stale(), std::vector<std::string>{theirs});
  EXPECT_FALSE(fs::exists(theirs));
  EXPECT_TRUE(fs::is_directory(dir + "/.staging-foreign"));
  for (int fd : {ready[0], ready[1], hold[0], hold[1]}) close(fd);
}

TEST_F(OutputSetTest, AWatchedFileGrowsUnderItsPartialNameAndIsRenamedWholeOrRemoved) {
  const std::string path = small() + "/board.csv";
  {
    out::AtomicFile f(path, ".partial");
    f.Write("header\n");
    EXPECT_TRUE(fs::exists(path + ".partial"));
    EXPECT_FALSE(fs::exists(path));
    f.Commit();
  }
  EXPECT_EQ(Slurp(path), "header\n");
  EXPECT_EQ(Names(small()), std::vector<std::string>{"board.csv"});
  { out::AtomicFile f(path, ".partial"); }  // not committed
  EXPECT_EQ(Names(small()), std::vector<std::string>{"board.csv"});
  EXPECT_EQ(Slurp(path), "header\n");
}

TEST(Printable, InvalidUtf8AndControlBytesAreEscapedValidTextIsKept) {
  EXPECT_EQ(out::Printable("scenarios/fig11.toml"), "scenarios/fig11.toml");
  EXPECT_EQ(out::Printable("bad\xff.toml"), "bad\\xff.toml");
  EXPECT_EQ(out::Printable("a\nb\x1b[2J"), "a\\x0ab\\x1b[2J");
  EXPECT_EQ(out::Printable("caf\xc3\xa9"), "caf\xc3\xa9");        // é
  EXPECT_EQ(out::Printable("\xc0\xaf"), "\\xc0\\xaf");           // overlong '/'
  EXPECT_EQ(out::Printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
}

}  // namespace
}  // namespace svoc::test
