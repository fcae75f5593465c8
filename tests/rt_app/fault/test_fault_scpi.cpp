// svoc-fault's SCPI backends against a fake instrument: a TCP server thread on 127.0.0.1 (port 0)
// that records every byte it receives and answers *IDN?, and a pty pair for the serial backend.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "rt_app/fault/errors.hpp"
#include "tests/support/fault_test_util.hpp"

namespace svoc::fault {
namespace {

using test::Cli;
using test::CliResult;
using test::ScpiServer;

bool Has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

std::string Lines(std::initializer_list<const char*> l) {
  std::string s;
  for (const char* x : l) s += std::string(x) + "\n";
  return s;
}

std::vector<std::string> Args(const ScpiServer& srv, const std::string& profile, std::vector<std::string> cmd) {
  std::vector<std::string> a{"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", srv.sport(), "--profile", profile,
                             "--bench", test::BenchFile("bench_" + profile + ".toml"), "--arm"};
  a.insert(a.end(), cmd.begin(), cmd.end());
  return a;
}

struct Case {
  const char* profile;
  const char* idn;
  std::vector<std::string> cmd;
  std::string expected;
};

void RunCase(const Case& c) {
  SCOPED_TRACE(std::string(c.profile) + " " + c.cmd[0]);
  ScpiServer srv(c.idn);
  const CliResult r = Cli(Args(srv, c.profile, c.cmd));
  EXPECT_EQ(r.rc, kExitOk) << r.out << r.err;
  EXPECT_EQ(srv.accepted(), 1);
  EXPECT_EQ(srv.all(), c.expected);
  EXPECT_TRUE(Has(r.out, "ok\n")) << r.out;
}

const std::vector<std::string> kSagA{"sag", "a", "0.1pu", "--for", "100ms"};
const std::vector<std::string> kFaultBc{"fault", "bc", "0.05pu", "--for", "200ms"};
const std::vector<std::string> kClear{"clear"};

// ---- exact command sequences per vendor profile ----
TEST(FaultScpiChroma, ASagOfPhaseASendsTheSequenceOfTheManual) {
  RunCase({"chroma_61800", test::kChromaIdn, kSagA,
           Lines({"*IDN?", "TRIG OFF", "OUTP:MODE LIST", "INST:COUP NONE", "LIST:BASE TIME", "LIST:COUN 1",
                  "INST:NSEL 1", "LIST:DWEL 100.0,1.0", "LIST:VOLT:AC:STAR 5.00,50.00", "LIST:VOLT:AC:END 5.00,50.00",
                  "INST:NSEL 2", "LIST:DWEL 100.0,1.0", "LIST:VOLT:AC:STAR 50.00,50.00", "LIST:VOLT:AC:END 50.00,50.00",
                  "INST:NSEL 3", "LIST:DWEL 100.0,1.0", "LIST:VOLT:AC:STAR 50.00,50.00", "LIST:VOLT:AC:END 50.00,50.00",
                  "TRIG ON", "*OPC?"})});
}
TEST(FaultScpiChroma, ATwoPhaseFaultSendsTheSequenceOfTheManual) {
  RunCase({"chroma_61800", test::kChromaIdn, kFaultBc,
           Lines({"*IDN?", "TRIG OFF", "OUTP:MODE LIST", "INST:COUP NONE", "LIST:BASE TIME", "LIST:COUN 1",
                  "INST:NSEL 1", "LIST:DWEL 200.0,1.0", "LIST:VOLT:AC:STAR 50.00,50.00", "LIST:VOLT:AC:END 50.00,50.00",
                  "INST:NSEL 2", "LIST:DWEL 200.0,1.0", "LIST:VOLT:AC:STAR 2.50,50.00", "LIST:VOLT:AC:END 2.50,50.00",
                  "INST:NSEL 3", "LIST:DWEL 200.0,1.0", "LIST:VOLT:AC:STAR 2.50,50.00", "LIST:VOLT:AC:END 2.50,50.00",
                  "TRIG ON", "*OPC?"})});
}
TEST(FaultScpiChroma, ClearRestoresNominalVoltageAndFrequency) {
  RunCase({"chroma_61800", test::kChromaIdn, kClear,
           Lines({"*IDN?", "TRIG OFF", "OUTP:MODE FIXED", "INST:COUP NONE", "INST:NSEL 1", "VOLT:AC 50.00",
                  "INST:NSEL 2", "VOLT:AC 50.00", "INST:NSEL 3", "VOLT:AC 50.00", "FREQ 50.00", "*OPC?"})});
}

TEST(FaultScpiPacific, ASagOfPhaseASendsTheSequenceOfTheManual) {
  RunCase({"pacific_power", test::kPacificIdn, kSagA,
           Lines({"*IDN?", ":PROG:NAME 99",
                  ":PROG:DEF VOLT1,50.00,VOLT2,50.00,VOLT3,50.00,FREQ,50.00,"
                  "SEG,1,VSEG1,5.00,VSEG2,50.00,VSEG3,50.00,TSEG,0.0010,"
                  "SEG,2,VSEG1,5.00,VSEG2,50.00,VSEG3,50.00,TSEG,0.0990,"
                  "SEG,3,VSEG1,50.00,VSEG2,50.00,VSEG3,50.00,TSEG,0.0010,LAST",
                  ":PROG:EXEC", "*TRG", "*OPC?"})});
}
TEST(FaultScpiPacific, ATwoPhaseFaultSendsTheSequenceOfTheManual) {
  RunCase({"pacific_power", test::kPacificIdn, kFaultBc,
           Lines({"*IDN?", ":PROG:NAME 99",
                  ":PROG:DEF VOLT1,50.00,VOLT2,50.00,VOLT3,50.00,FREQ,50.00,"
                  "SEG,1,VSEG1,50.00,VSEG2,2.50,VSEG3,2.50,TSEG,0.0010,"
                  "SEG,2,VSEG1,50.00,VSEG2,2.50,VSEG3,2.50,TSEG,0.1990,"
                  "SEG,3,VSEG1,50.00,VSEG2,50.00,VSEG3,50.00,TSEG,0.0010,LAST",
                  ":PROG:EXEC", "*TRG", "*OPC?"})});
}
TEST(FaultScpiPacific, ClearRestoresNominalVoltageAndFrequency) {
  RunCase({"pacific_power", test::kPacificIdn, kClear,
           Lines({"*IDN?", "ABOR", ":SOUR:VOLT1,50.00", ":SOUR:VOLT2,50.00", ":SOUR:VOLT3,50.00", ":SOUR:FREQ,50.00",
                  "*OPC?"})});
}

TEST(FaultScpiAmetek, ASagOfPhaseASendsTheSequenceOfTheManual) {
  RunCase({"ametek_ci", test::kAmetekIdn, kSagA,
           Lines({"*IDN?", "ABOR", "INST:COUP NONE", "INST:NSEL 1", "VOLT:MODE LIST", "LIST:VOLT 5.00,50.00",
                  "LIST:VOLT:SLEW MAX,MAX", "LIST:DWEL 0.1000,0.0010", "LIST:COUN 1", "LIST:STEP AUTO", "TRIG:SOUR BUS",
                  "INIT", "*TRG", "*OPC?"})});
}
TEST(FaultScpiAmetek, ATwoPhaseFaultSendsTheSequenceOfTheManual) {
  RunCase({"ametek_ci", test::kAmetekIdn, kFaultBc,
           Lines({"*IDN?", "ABOR", "INST:COUP NONE", "INST:NSEL 2", "VOLT:MODE LIST", "LIST:VOLT 2.50,50.00",
                  "LIST:VOLT:SLEW MAX,MAX", "INST:NSEL 3", "VOLT:MODE LIST", "LIST:VOLT 2.50,50.00",
                  "LIST:VOLT:SLEW MAX,MAX", "LIST:DWEL 0.2000,0.0010", "LIST:COUN 1", "LIST:STEP AUTO", "TRIG:SOUR BUS",
                  "INIT", "*TRG", "*OPC?"})});
}
TEST(FaultScpiAmetek, ClearRestoresNominalVoltageAndFrequency) {
  RunCase({"ametek_ci", test::kAmetekIdn, kClear,
           Lines({"*IDN?", "ABOR", "INST:COUP NONE", "INST:NSEL 1", "VOLT:MODE FIX", "VOLT:SLEW MAX", "VOLT 50.00",
                  "INST:NSEL 2", "VOLT:MODE FIX", "VOLT:SLEW MAX", "VOLT 50.00", "INST:NSEL 3", "VOLT:MODE FIX",
                  "VOLT:SLEW MAX", "VOLT 50.00", "FREQ 50.00", "*OPC?"})});
}

// ---- safety ----
TEST(FaultScpiSafety, NotArmedSendsNothing) {
  ScpiServer srv(test::kChromaIdn);
  auto a = Args(srv, "chroma_61800", kSagA);
  a.erase(std::find(a.begin(), a.end(), "--arm"));
  const CliResult r = Cli(a);
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "not armed")) << r.err;
  EXPECT_EQ(srv.accepted(), 0);
  EXPECT_EQ(srv.all(), "");
}

TEST(FaultScpiSafety, DryRunSendsNothingAndPrintsTheBytes) {
  ScpiServer srv(test::kChromaIdn);
  auto a = Args(srv, "chroma_61800", kSagA);
  a.insert(a.begin(), "--dry-run");
  const CliResult r = Cli(a);
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_EQ(srv.accepted(), 0);
  EXPECT_TRUE(Has(r.out, "  > *IDN?")) << r.out;
  EXPECT_TRUE(Has(r.out, "  > LIST:VOLT:AC:STAR 5.00,50.00\n")) << r.out;
  EXPECT_TRUE(Has(r.out, "  > TRIG ON\n")) << r.out;
}

TEST(FaultScpiSafety, ALimitViolationSendsNothing) {
  ScpiServer srv(test::kChromaIdn);
  std::vector<std::string> a{"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", srv.sport(), "--bench",
                             test::BenchFile("strict.toml", 0.2), "--arm", "sag", "a", "0.1pu", "--for", "100ms"};
  CliResult r = Cli(a);
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "limit violation")) << r.err;
  EXPECT_TRUE(Has(r.err, "min_residual_pu")) << r.err;
  a = {"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", srv.sport(), "--bench",
       test::BenchFile("short.toml", 0.0, 0.5), "--arm", "run", "fig11_fault_a_0p1"};
  r = Cli(a);
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "max_duration_s")) << r.err;
  a = {"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", srv.sport(), "--bench", test::BenchFile("b2.toml"),
       "--arm", "sag", "a", "0.1pu"};  // open-ended, not allowed by the bench
  r = Cli(a);
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "allow_open_ended")) << r.err;
  EXPECT_EQ(srv.accepted(), 0);
  EXPECT_EQ(srv.all(), "");
}

// max_events_per_minute counts the events of earlier commands too (the bench's history file).
TEST(FaultScpiSafety, RateLimitAcrossCommandsSendsNothing) {
  ScpiServer srv(test::kChromaIdn);
  const std::string bench = test::BenchFile("rate.toml", 0.0, 5.0, false, R"(["a", "b", "c", "ab", "bc", "ca", "abc"])", 3);
  std::vector<std::string> a{"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", srv.sport(), "--bench", bench,
                             "--arm", "sag", "a", "0.1pu", "--for", "50ms"};
  CliResult r = Cli(a);
  EXPECT_EQ(r.rc, kExitOk) << r.err;  // 2 events
  EXPECT_EQ(srv.accepted(), 1);
  r = Cli(a);                          // 2 more within the minute: 4 > 3
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "max_events_per_minute")) << r.err;
  EXPECT_TRUE(Has(r.err, "earlier commands")) << r.err;
  EXPECT_EQ(srv.accepted(), 1);        // nothing sent the second time
}

// A reply that never ends (no line end, more than any instrument answers) was reported as "no reply".
TEST(FaultScpiSafety, AnEndlessReplyIsReportedAsTooLongNotAsNoReply) {
  ScpiServer srv(test::kChromaIdn);
  srv.SetRawIdn(std::string(10000, 'x'));
  CliResult r = Cli(Args(srv, "chroma_61800", kSagA));
  EXPECT_EQ(r.rc, kExitTarget);
  EXPECT_TRUE(Has(r.err, "reply longer than 4096 bytes without a line end")) << r.err;
  EXPECT_FALSE(Has(r.err, "no reply")) << r.err;
  srv.SetRawIdn("Chroma ATE,618");  // a partial answer, then silence
  r = Cli(Args(srv, "chroma_61800", kSagA));
  EXPECT_EQ(r.rc, kExitTarget);
  EXPECT_TRUE(Has(r.err, "incomplete reply")) << r.err;
  EXPECT_TRUE(Has(r.err, "Chroma ATE,618")) << r.err;
}

// Bytes >= 0x80 of an instrument's answer were echoed raw to the terminal (a C1 CSI 0x9B drives it
// like ESC [). Now every non-ASCII byte is shown as \xNN, like the control bytes.
TEST(FaultScpiSafety, NonAsciiBytesOfAReplyAreEscapedNotEchoedRaw) {
  ScpiServer srv(test::kChromaIdn);
  srv.SetRawIdn("Keysight\x9b" "2J\xc3\xa9\xff\n");
  const CliResult r = Cli(Args(srv, "chroma_61800", kSagA));
  EXPECT_EQ(r.rc, kExitTarget);
  EXPECT_TRUE(Has(r.err, "Keysight\\x9B2J\\xC3\\xA9\\xFF")) << r.err;
  for (const char c : r.err) EXPECT_LT(static_cast<unsigned char>(c), 0x80u) << "a raw non-ASCII byte in: " << r.err;
}

// The rate limit counted the events of a command that never reached the source (connection refused)
// and called them "sent". Now a command counts only once something was sent.
TEST(FaultScpiSafety, ACommandThatSentNothingDoesNotCountAgainstTheRateLimit) {
  int port;
  { ScpiServer closed(test::kChromaIdn); port = closed.port(); }
  const std::string bench = test::BenchFile("rate_refused.toml", 0.0, 5.0, false, R"(["a", "b", "c", "ab", "bc", "ca", "abc"])", 3);
  std::vector<std::string> a{"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", std::to_string(port), "--bench",
                             bench, "--arm", "sag", "a", "0.1pu", "--for", "50ms"};
  for (int i = 0; i < 3; ++i) {  // 3 x 2 events refused: none sent
    const CliResult r = Cli(a);
    EXPECT_EQ(r.rc, kExitTarget) << r.err;
    EXPECT_TRUE(Has(r.err, "cannot connect")) << r.err;
  }
  ScpiServer srv(test::kChromaIdn);
  a[5] = srv.sport();
  CliResult r = Cli(a);
  EXPECT_EQ(r.rc, kExitOk) << "refused by the rate limit for commands that were never sent: " << r.err;
  r = Cli(a);  // 2 + 2 sent within the minute: 4 > 3
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "2 sent by earlier commands")) << r.err;
}

TEST(FaultScpiSafety, AWrongInstrumentGetsOnlyTheIdnQuery) {
  ScpiServer srv("Keysight Technologies,AC6804B,MY123,A.01");
  const CliResult r = Cli(Args(srv, "chroma_61800", kSagA));
  EXPECT_EQ(r.rc, kExitTarget);
  EXPECT_TRUE(Has(r.err, "does not match the profile chroma_61800")) << r.err;
  EXPECT_EQ(srv.all(), "*IDN?\n");
}

TEST(FaultScpiSafety, AConnectionDropMidSequenceRestoresNominal) {
  ScpiServer srv(test::kChromaIdn, 4);  // the first connection dies after *IDN? + 3 lines
  const CliResult r = Cli(Args(srv, "chroma_61800", kSagA));
  EXPECT_EQ(r.rc, kExitTarget) << r.out << r.err;
  EXPECT_TRUE(Has(r.err, "connection")) << r.err;
  EXPECT_TRUE(Has(r.err, "restored nominal on all phases")) << r.err;
  const auto conns = srv.connections();
  ASSERT_EQ(conns.size(), 2u);
  EXPECT_EQ(conns[0].substr(0, 6), "*IDN?\n");
  EXPECT_EQ(conns[1], Lines({"*IDN?", "TRIG OFF", "OUTP:MODE FIXED", "INST:COUP NONE", "INST:NSEL 1", "VOLT:AC 50.00",
                             "INST:NSEL 2", "VOLT:AC 50.00", "INST:NSEL 3", "VOLT:AC 50.00", "FREQ 50.00", "*OPC?"}));
}

TEST(FaultScpiSafety, NoServerIsATargetError) {
  int port;
  { ScpiServer srv(test::kChromaIdn); port = srv.port(); }  // closed again
  std::vector<std::string> a{"--target", "scpi-tcp", "--host", "127.0.0.1", "--port", std::to_string(port), "--bench",
                             test::BenchFile("b3.toml"), "--arm", "clear"};
  const CliResult r = Cli(a);
  EXPECT_EQ(r.rc, kExitTarget);
  EXPECT_TRUE(Has(r.err, "cannot connect")) << r.err;
}

TEST(FaultScpi, StatusQueriesEachPhasesVoltageAndTheFrequency) {
  ScpiServer srv(test::kAmetekIdn);
  const CliResult r = Cli(Args(srv, "ametek_ci", {"status"}));
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_EQ(srv.all(), Lines({"*IDN?", "INST:NSEL 1", "VOLT?", "INST:NSEL 2", "VOLT?", "INST:NSEL 3", "VOLT?", "FREQ?"}));
  EXPECT_TRUE(Has(r.out, "VOLT? -> 0")) << r.out;
}

TEST(FaultScpi, RunScenarioShowsProgress) {
  ScpiServer srv(test::kChromaIdn);
  const std::string sc = test::TempFile("short.toml", "name = \"short\"\nduration_s = 0.4\n[initial]\np_total_w = 600.0\n"
                                                      "[[grid]]\nt_s = 0.1\nphases = \"a\"\nresidual_pu = 0.5\n"
                                                      "[[grid]]\nt_s = 0.3\nphases = \"a\"\nclear = true\n");
  const CliResult r = Cli(Args(srv, "chroma_61800", {"run", sc}));
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "[+0.100 s] 1/1 a to 0.500 pu for 0.200 s")) << r.out;
  EXPECT_TRUE(Has(r.out, "[+0.400 s] done")) << r.out;
  EXPECT_TRUE(Has(r.out, "setpoints are not sent")) << r.out;
  EXPECT_TRUE(Has(srv.all(), "LIST:VOLT:AC:STAR 25.00,50.00\n")) << srv.all();
}

// ---- serial backend through a pty pair ----
TEST(FaultScpiSerial, ASagReachesASerialSourceThroughAPty) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);
  const int keep = ::open(slave.c_str(), O_RDWR | O_NOCTTY);  // keeps the slave side alive, raw, no echo
  ASSERT_GE(keep, 0);
  termios t{};
  ::tcgetattr(keep, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(keep, TCSANOW, &t);

  std::atomic<bool> stop{false};
  std::string got;
  std::thread dev([&] {
    std::string buf;
    while (!stop) {
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char tmp[512];
      const ssize_t n = ::read(master, tmp, sizeof tmp);
      if (n <= 0) continue;
      got.append(tmp, static_cast<std::size_t>(n));
      buf.append(tmp, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buf.find('\n')) != std::string::npos) {
        const std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        std::string reply = line == "*IDN?" ? std::string(test::kAmetekIdn) + "\r\n" : line == "*OPC?" ? "1\r\n" : "";
        if (!reply.empty()) (void)!::write(master, reply.data(), reply.size());
      }
    }
  });
  const CliResult r = Cli({"--target", "scpi-serial", "--device", slave, "--baud", "115200", "--profile", "ametek_ci",
                           "--bench", test::BenchFile("serial.toml"), "--arm", "sag", "a", "0.1pu", "--for", "100ms"});
  stop = true;
  dev.join();
  ::close(keep);
  ::close(master);
  EXPECT_EQ(r.rc, kExitOk) << r.out << r.err;
  EXPECT_EQ(got, Lines({"*IDN?", "ABOR", "INST:COUP NONE", "INST:NSEL 1", "VOLT:MODE LIST", "LIST:VOLT 5.00,50.00",
                        "LIST:VOLT:SLEW MAX,MAX", "LIST:DWEL 0.1000,0.0010", "LIST:COUN 1", "LIST:STEP AUTO",
                        "TRIG:SOUR BUS", "INIT", "*TRG", "*OPC?"}));
}

}  // namespace
}  // namespace svoc::fault
