// Command authentication (rt_app/security, docs/HIL.md "Security"), no sockets: HMAC-SHA256 against
// RFC 4231, sign / verify of the real LCM types, every single-bit flip, replay, stale counters, the
// channel binding, wrong keys, and the key-file checks (mode, owner, format).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>

#include "rt_app/security/auth.hpp"
#include "rt_app/security/auth_config.hpp"

namespace svoc::security {
namespace {

namespace fs = std::filesystem;

std::string HexOf(const std::uint8_t* d, std::size_t n) {
  static const char* k = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += k[d[i] >> 4];
    s += k[d[i] & 15];
  }
  return s;
}
std::vector<std::uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(Auth, HmacSha256MatchesRfc4231TestVectors) {
  struct V {
    std::vector<std::uint8_t> key, data;
    const char* mac;
  };
  std::vector<std::uint8_t> k4;
  for (int i = 1; i <= 25; ++i) k4.push_back(static_cast<std::uint8_t>(i));
  const std::vector<V> v = {
      {std::vector<std::uint8_t>(20, 0x0b), Bytes("Hi There"),
       "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"},
      {Bytes("Jefe"), Bytes("what do ya want for nothing?"),
       "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"},
      {std::vector<std::uint8_t>(20, 0xaa), std::vector<std::uint8_t>(50, 0xdd),
       "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe"},
      {k4, std::vector<std::uint8_t>(50, 0xcd), "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b"},
      {std::vector<std::uint8_t>(131, 0xaa), Bytes("Test Using Larger Than Block-Size Key - Hash Key First"),
       "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54"},
      {std::vector<std::uint8_t>(131, 0xaa),
       Bytes("This is a test using a larger than block-size key and a larger than block-size data. The key needs to "
             "be hashed before being used by the HMAC algorithm."),
       "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2"},
  };
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::uint8_t out[kMacSize];
    HmacSha256(v[i].key.data(), v[i].key.size(), v[i].data.data(), v[i].data.size(), out);
    EXPECT_EQ(HexOf(out, kMacSize), v[i].mac) << "RFC 4231 test case " << (i < 4 ? i + 1 : i + 2);
  }
}

// A receiver start long before every message of the window tests (the start check has its own test).
const std::int64_t kLongAgo = UtimeNow() - 3'600'000'000;

std::shared_ptr<const Key> TestKey(std::uint8_t seed = 1) {
  Key k;
  for (int i = 0; i < 32; ++i) k.bytes.push_back(static_cast<std::uint8_t>(seed * 31 + i * 7));
  k.file = "test";
  return std::make_shared<const Key>(k);
}

svoc_lcm::setpoint_t Setpoint() {
  svoc_lcm::setpoint_t m{};
  m.utime = 1234;
  m.seq = 42;
  for (int x = 0; x < 3; ++x) {
    m.p_w[x] = 100.0 + x;
    m.q_var[x] = -5.0 * x;
  }
  return m;
}

template <typename M>
std::vector<std::uint8_t> Encode(const M& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

TEST(Auth, AuthFieldsAreTheLast40BytesOfTheEncoding) {
  // The verifier reads the counter and the MAC from the raw bytes: they must be the trailer.
  svoc_lcm::setpoint_t s = Setpoint();
  svoc_lcm::grid_event_t g{};
  s.auth_counter = g.auth_counter = 0x0102030405060708;
  for (int i = 0; i < 32; ++i) s.auth_mac[i] = g.auth_mac[i] = static_cast<std::uint8_t>(0xa0 + i);
  for (const auto& b : {Encode(s), Encode(g)}) {
    ASSERT_GE(b.size(), 48u);
    EXPECT_EQ(Verifier::CounterOf(b.data(), b.size()), 0x0102030405060708);
    for (int i = 0; i < 32; ++i) EXPECT_EQ(b[b.size() - 32 + i], 0xa0 + i);
  }
}

TEST(Auth, SignedMessagesVerifyAndTheCounterIsTheSendersClock) {
  auto key = TestKey();
  Signer s(key);
  Verifier v(key, 5.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();
  s.Sign("SVOC_SETPOINT", &m);
  const std::int64_t now = UtimeNow();
  EXPECT_NEAR(static_cast<double>(m.auth_counter), static_cast<double>(now), 1e6);
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, now), Reason::kOk);
  svoc_lcm::grid_event_t g{};
  g.seq = 7;
  g.phases[0] = 1;
  g.has_residual = 1;
  g.residual_pu = 0.1;
  s.Sign("SVOC_GRID_EVENT", &g);
  EXPECT_GT(g.auth_counter, m.auth_counter) << "strictly increasing";
  EXPECT_EQ(v.CheckMessage("SVOC_GRID_EVENT", g, now), Reason::kOk);
  // Many in a row without the clock advancing: still strictly increasing, all accepted.
  std::int64_t last = g.auth_counter;
  for (int i = 0; i < 100; ++i) {
    s.Sign("SVOC_SETPOINT", &m);
    ASSERT_GT(m.auth_counter, last);
    last = m.auth_counter;
    ASSERT_EQ(v.CheckMessage("SVOC_SETPOINT", m, UtimeNow()), Reason::kOk);
  }
  EXPECT_EQ(v.counts().ok, 102u);
  EXPECT_EQ(v.counts().rejected(), 0u);
}

TEST(Auth, EverySingleBitFlipOfASignedMessageIsABadMac) {
  auto key = TestKey();
  Signer s(key);
  svoc_lcm::setpoint_t m = Setpoint();
  s.Sign("SVOC_SETPOINT", &m);
  const std::vector<std::uint8_t> good = Encode(m);
  const std::int64_t now = UtimeNow();
  std::size_t flips = 0, bad_mac = 0, other = 0;
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<std::uint8_t> b = good;
      b[byte] ^= static_cast<std::uint8_t>(1u << bit);
      Verifier v(key, 5.0, kLongAgo);  // fresh: no replay state
      const Reason r = v.Check("SVOC_SETPOINT", b.data(), b.size(), now);
      ++flips;
      if (r == Reason::kBadMac) {
        ++bad_mac;
      } else {
        ++other;
        ADD_FAILURE() << "flip of bit " << bit << " of byte " << byte << ": " << ReasonName(r);
      }
    }
  }
  EXPECT_EQ(flips, good.size() * 8);
  EXPECT_EQ(bad_mac, flips);
  EXPECT_EQ(other, 0u);
  // Truncated or extended: bad MAC as well.
  Verifier v(key, 5.0, kLongAgo);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", good.data(), good.size() - 1, now), Reason::kBadMac);
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", longer.data(), longer.size(), now), Reason::kBadMac);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", good.data(), 10, now), Reason::kBadMac);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", good.data(), good.size(), now), Reason::kOk);
}

TEST(Auth, ZeroMacIsUnauthenticated) {
  Verifier v(TestKey(), 5.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();  // plain LCM: counter 0, MAC zero
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, UtimeNow()), Reason::kUnauthenticated);
  m.auth_counter = UtimeNow();  // a counter alone does not help
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, UtimeNow()), Reason::kUnauthenticated);
  EXPECT_EQ(v.counts().unauthenticated, 2u);
}

TEST(Auth, ReplayOfAnAcceptedMessageIsRejected) {
  auto key = TestKey();
  Signer s(key);
  Verifier v(key, 5.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();
  s.Sign("SVOC_SETPOINT", &m);
  const auto wire = Encode(m);
  const std::int64_t now = UtimeNow();
  EXPECT_EQ(v.Check("SVOC_SETPOINT", wire.data(), wire.size(), now), Reason::kOk);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", wire.data(), wire.size(), now), Reason::kReplayed);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", wire.data(), wire.size(), now + 1000), Reason::kReplayed);
  // An older signed message (lower counter) after a newer one: replayed too.
  svoc_lcm::setpoint_t older = Setpoint();
  s.SignWithCounter("SVOC_SETPOINT", &older, m.auth_counter - 10);
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", older, now), Reason::kReplayed);
  // A fresh one goes through.
  s.Sign("SVOC_SETPOINT", &m);
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, now), Reason::kOk);
  EXPECT_EQ(v.counts().replayed, 3u);
  // After a receiver restart (empty replay state) the capture is refused as stale once the window has passed.
  Verifier restarted(key, 5.0, kLongAgo);
  EXPECT_EQ(restarted.Check("SVOC_SETPOINT", wire.data(), wire.size(), now + 6'000'000), Reason::kStale);
}

TEST(Auth, CounterOutsideTheWindowIsStale) {
  auto key = TestKey();
  Signer s(key);
  Verifier v(key, 5.0, kLongAgo);
  const std::int64_t now = UtimeNow();
  svoc_lcm::setpoint_t m = Setpoint();
  s.SignWithCounter("SVOC_SETPOINT", &m, now - 5'000'001);
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, now), Reason::kStale);
  s.SignWithCounter("SVOC_SETPOINT", &m, now + 5'000'001);  // from the future (skewed / pre-computed)
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, now), Reason::kStale);
  s.SignWithCounter("SVOC_SETPOINT", &m, now - 4'999'000);
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, now), Reason::kOk);
  EXPECT_EQ(v.counts().stale, 2u);
}

// A command captured in the last seconds, replayed into a receiver that restarted since: within the
// window, never seen by the new process (no replay state), but older than its start: stale.
TEST(Auth, ACounterFromBeforeTheReceiversStartIsStaleEvenWithinTheWindow) {
  auto key = TestKey();
  Signer s(key);
  const std::int64_t now = UtimeNow();
  svoc_lcm::setpoint_t m = Setpoint();
  s.SignWithCounter("SVOC_SETPOINT", &m, now - 2'000'000);  // captured 2 s ago (window 5 s)
  Verifier old_process(key, 5.0, now - 10'000'000);
  EXPECT_EQ(old_process.CheckMessage("SVOC_SETPOINT", m, now), Reason::kOk) << "fresh for the process that was running";
  Verifier restarted(key, 5.0, now - 1'000'000);  // started 1 s ago
  EXPECT_EQ(restarted.CheckMessage("SVOC_SETPOINT", m, now), Reason::kStale);
  EXPECT_EQ(restarted.counts().stale, 1u);
  s.SignWithCounter("SVOC_SETPOINT", &m, now - 999'999);  // signed after the restart: accepted
  EXPECT_EQ(restarted.CheckMessage("SVOC_SETPOINT", m, now), Reason::kOk);
}

// Every authenticated type has a fixed size. A signed message padded with zero bytes ends in 32 zero
// bytes: read as "unauthenticated" before; it is a wrong length (ack error 5, counted as bad_mac).
TEST(Auth, APaddedOrTruncatedSignedMessageIsAWrongLength) {
  auto key = TestKey();
  Signer s(key);
  Verifier v(key, 5.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();
  s.Sign("SVOC_SETPOINT", &m);
  std::vector<std::uint8_t> padded = Encode(m);
  padded.insert(padded.end(), 32, 0);
  const std::int64_t now = UtimeNow();
  EXPECT_EQ(v.CheckAs<svoc_lcm::setpoint_t>("SVOC_SETPOINT", padded.data(), padded.size(), now), Reason::kWrongLength);
  EXPECT_EQ(v.CheckAs<svoc_lcm::setpoint_t>("SVOC_SETPOINT", padded.data(), padded.size() - 33, now), Reason::kWrongLength);
  EXPECT_EQ(AckError(Reason::kWrongLength), 5);
  EXPECT_STREQ(ReasonName(Reason::kWrongLength), "wrong length");
  EXPECT_EQ(v.counts().bad_mac, 2u);
  EXPECT_EQ(v.counts().unauthenticated, 0u);
  EXPECT_EQ(v.CheckAs<svoc_lcm::setpoint_t>("SVOC_SETPOINT", padded.data(), padded.size() - 32, now), Reason::kOk);
}

TEST(Auth, MessageSignedForOneChannelIsABadMacOnAnother) {
  auto key = TestKey();
  Signer s(key);
  Verifier v(key, 5.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();
  s.Sign("SVOC_SETPOINT", &m);
  const auto wire = Encode(m);
  EXPECT_EQ(v.Check("SVOC_GRID_EVENT", wire.data(), wire.size(), UtimeNow()), Reason::kBadMac);
  EXPECT_EQ(v.Check("SVOC_SETPOINT_", wire.data(), wire.size(), UtimeNow()), Reason::kBadMac);
  EXPECT_EQ(v.Check("SVOC_SETPOIN", wire.data(), wire.size(), UtimeNow()), Reason::kBadMac);
  EXPECT_EQ(v.Check("SVOC_SETPOINT", wire.data(), wire.size(), UtimeNow()), Reason::kOk);
}

TEST(Auth, WrongKeyIsABadMac) {
  Signer s(TestKey(1));
  Verifier v(TestKey(2), 5.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();
  s.Sign("SVOC_SETPOINT", &m);
  EXPECT_EQ(v.CheckMessage("SVOC_SETPOINT", m, UtimeNow()), Reason::kBadMac);
  EXPECT_EQ(v.counts().bad_mac, 1u);
}

TEST(Auth, AckErrorCodesAndNames) {
  EXPECT_EQ(AckError(Reason::kOk), 0);
  EXPECT_EQ(AckError(Reason::kUnauthenticated), 4);
  EXPECT_EQ(AckError(Reason::kBadMac), 5);
  EXPECT_EQ(AckError(Reason::kReplayed), 6);
  EXPECT_EQ(AckError(Reason::kStale), 7);
  EXPECT_STREQ(ReasonName(Reason::kBadMac), "bad mac");
}

struct TmpDir {
  fs::path p = fs::temp_directory_path() / ("svoc_auth_test_" + std::to_string(::getpid()));
  TmpDir() { fs::create_directories(p); }
  ~TmpDir() { fs::remove_all(p); }
};

TEST(AuthKeyFile, GeneratedKeyIsMode0600AndLoads) {
  TmpDir d;
  const std::string path = (d.p / "sub" / "ops.key").string();
  WriteKeyFile(path);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(::stat((d.p / "sub").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u) << "a created parent directory is private";
  const Key k = LoadKeyFile(path);
  EXPECT_EQ(k.bytes.size(), 32u);
  EXPECT_EQ(k.file, path);
  // Never overwritten.
  try {
    WriteKeyFile(path);
    FAIL() << "overwrote an existing key";
  } catch (const AuthError& e) {
    EXPECT_NE(std::string(e.what()).find("not overwritten"), std::string::npos) << e.what();
  }
  // Two keys differ.
  const std::string p2 = (d.p / "other.key").string();
  WriteKeyFile(p2);
  EXPECT_NE(LoadKeyFile(p2).bytes, k.bytes);
}

void ExpectKeyError(const std::string& path, const std::vector<std::string>& parts) {
  try {
    (void)LoadKeyFile(path);
    ADD_FAILURE() << path << ": accepted";
  } catch (const AuthError& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "missing \"" << p << "\" in: " << e.what();
  }
}

TEST(AuthKeyFile, GroupOrOtherReadableKeyIsRefusedNamingFileAndMode) {
  TmpDir d;
  const std::string path = (d.p / "ops.key").string();
  WriteKeyFile(path);
  ASSERT_EQ(::chmod(path.c_str(), 0644), 0);
  ExpectKeyError(path, {path, "0644", "too open", "chmod 600"});
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  ExpectKeyError(path, {path, "0640"});
  ASSERT_EQ(::chmod(path.c_str(), 0604), 0);
  ExpectKeyError(path, {path, "0604"});
  ASSERT_EQ(::chmod(path.c_str(), 0400), 0);
  EXPECT_EQ(LoadKeyFile(path).bytes.size(), 32u) << "0400 is fine";
}

TEST(AuthKeyFile, KeyNotOwnedByTheRunningUserIsRefused) {
  TmpDir d;
  const std::string path = (d.p / "ops.key").string();
  WriteKeyFile(path);
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to chown";
  ASSERT_EQ(::chown(path.c_str(), 12345, 12345), 0);
  ExpectKeyError(path, {path, "owned by uid 12345", "not by the running user"});
}

TEST(AuthKeyFile, MissingShortOrGarbledKeyIsRefused) {
  TmpDir d;
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = (d.p / name).string();
    std::ofstream(p) << text;
    ::chmod(p.c_str(), 0600);
    return p;
  };
  ExpectKeyError((d.p / "nope.key").string(), {"nope.key", "does not exist", "svoc-fault keygen"});
  ExpectKeyError(write("short.key", std::string(62, 'a') + "\n"), {"short.key", "too short", "31 bytes"});
  ExpectKeyError(write("garbled.key", std::string(63, 'a') + "g\n"), {"garbled.key", "hex", "'g'"});
  ExpectKeyError(write("odd.key", std::string(65, 'a')), {"odd.key", "odd number"});
  ExpectKeyError(write("binary.key", std::string(32, '\x01')), {"binary.key", "binary byte"});
  ExpectKeyError(write("zero.key", std::string(64, '0')), {"zero.key", "same"});
  ExpectKeyError(write("empty.key", ""), {"empty.key", "too short"});
  ExpectKeyError(d.p.string(), {"not a regular file"});
  // Comments and whitespace are fine.
  std::string hex;
  for (int i = 0; i < 32; ++i) hex += "0123456789abcdef"[i % 16], hex += "fedcba9876543210"[i % 16];
  const Key k = LoadKeyFile(write("ok.key", "# comment\n" + hex.substr(0, 32) + "\n  " + hex.substr(32) + "\r\n"));
  EXPECT_EQ(k.bytes.size(), 32u);
}

// A FIFO in the key file's place blocked svoc-fault and svoc-rt forever in open(). Refused at once
// as "not a regular file" (run in a child with a deadline, so a regression fails instead of hanging).
TEST(AuthKeyFile, AFifoAsTheKeyFileIsRefusedWithoutBlocking) {
  TmpDir d;
  const std::string path = (d.p / "fifo.key").string();
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    int rc = 3;
    try {
      (void)LoadKeyFile(path);
      rc = 1;
    } catch (const AuthError& e) {
      rc = std::string(e.what()).find("not a regular file") != std::string::npos ? 0 : 2;
    }
    ::_exit(rc);
  }
  int st = 0;
  pid_t done = 0;
  for (int i = 0; i < 500 && done == 0; ++i) {  // 5 s
    done = ::waitpid(pid, &st, WNOHANG);
    if (done == 0) ::usleep(10'000);
  }
  if (done == 0) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &st, 0);
    FAIL() << "LoadKeyFile blocked on a FIFO";
  }
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << "1: accepted, 2: another error";
}

// keygen on a full disk left an empty 0600 key file that blocked every later keygen. Now the key is
// written to a temporary file and linked into place only when complete: a failed write (here the
// file-size limit, which fails the write exactly like ENOSPC) leaves no key file and no debris.
TEST(AuthKeyFile, AFailedKeygenWriteLeavesNoKeyFileAndTheNextKeygenWorks) {
  TmpDir d;
  const std::string path = (d.p / "ops.key").string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{16, 16};  // bytes: the key text is ~170
    ::setrlimit(RLIMIT_FSIZE, &lim);
    int rc = 1;
    try {
      WriteKeyFile(path);
    } catch (const AuthError& e) {
      rc = std::string(e.what()).find("no key file written") != std::string::npos ? 0 : 2;
    }
    ::_exit(rc);
  }
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << "1: the write did not fail, 2: another error";
  EXPECT_FALSE(fs::exists(path)) << "a partial key file was left behind";
  EXPECT_TRUE(fs::is_empty(d.p)) << "the temporary file was left behind";
  WriteKeyFile(path);  // disk space back: keygen works
  EXPECT_EQ(LoadKeyFile(path).bytes.size(), 32u);
}

TEST(AuthConfig, KeyFileResolutionAndLanCheck) {
  SecurityConfig c;
  c.key_file = "~/.config/svoc-hil/ops.key";
  ::setenv("HOME", "/home/op", 1);
  ::unsetenv(kKeyFileEnv);
  EXPECT_EQ(ResolveKeyFile("", c), "/home/op/.config/svoc-hil/ops.key");
  ::setenv(kKeyFileEnv, "/tmp/env.key", 1);
  EXPECT_EQ(ResolveKeyFile("", c), "/tmp/env.key");
  EXPECT_EQ(ResolveKeyFile("/x/cli.key", c), "/x/cli.key");
  ::unsetenv(kKeyFileEnv);
  c.require_auth = false;
  EXPECT_FALSE(LoadAuthSetup("", c).key) << "not required: no key needed";
  c.require_auth = true;
  c.key_file = "/nonexistent/ops.key";
  try {
    (void)LoadAuthSetup("", c);
    FAIL();
  } catch (const AuthError& e) {
    EXPECT_NE(std::string(e.what()).find("svoc-fault keygen"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("require_auth"), std::string::npos) << e.what();
  }
  io::LcmUrl u;
  EXPECT_EQ(CheckBusUrl("udpm://239.255.76.67:7668?ttl=0", false, &u), "");
  EXPECT_EQ(LanWarning("svoc-rt", "[hil] ops_url", u), "");
  EXPECT_NE(CheckBusUrl("udpm://239.255.76.67:7668?ttl=1", false, &u).find("allow_lan = true"), std::string::npos);
  EXPECT_EQ(CheckBusUrl("udpm://239.255.76.67:7668?ttl=1", true, &u), "");
  EXPECT_NE(LanWarning("svoc-rt", "[hil] ops_url", u).find("WARNING"), std::string::npos);
}

TEST(AuthCost, VerifyCostPerMessage) {
  auto key = TestKey();
  Signer s(key);
  Verifier v(key, 3600.0, kLongAgo);
  svoc_lcm::setpoint_t m = Setpoint();
  constexpr int kN = 20000;
  std::vector<std::vector<std::uint8_t>> wires;
  wires.reserve(kN);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kN; ++i) {
    s.Sign("SVOC_SETPOINT", &m);
    wires.push_back(Encode(m));
  }
  const auto t1 = std::chrono::steady_clock::now();
  const std::int64_t now = UtimeNow();
  int ok = 0;
  for (const auto& w : wires) ok += v.Check("SVOC_SETPOINT", w.data(), w.size(), now) == Reason::kOk;
  const auto t2 = std::chrono::steady_clock::now();
  EXPECT_EQ(ok, kN);
  const double sign_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / kN;
  const double verify_us = std::chrono::duration<double, std::micro>(t2 - t1).count() / kN;
  std::printf("setpoint_t (%zu bytes): sign + encode %.2f us, verify %.2f us per message (mean of %d)\n",
              wires[0].size(), sign_us, verify_us, kN);
  EXPECT_LT(verify_us, 100.0);
}

TEST(AuthLog, RateLimitedLogPrintsABurstThenCounts) {
  RateLimitedLog log(3, 60.0);
  int printed = 0;
  for (int i = 0; i < 100; ++i) printed += log.Print("svoc-test: rejected " + std::to_string(i));
  EXPECT_EQ(printed, 3);
  EXPECT_EQ(log.suppressed_total(), 97u);
}

}  // namespace
}  // namespace svoc::security
