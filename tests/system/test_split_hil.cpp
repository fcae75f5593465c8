// The split HIL over vcan0 (label vcan, inside scripts/vmrun.sh): svoc-board-emu --mode split as a
// process, the host half (svoc-rt's SplitCanHost) in this process on a SocketCAN socket, lock-step
// over a shortened fig11 for can:1M and canfd:1M/5M. Every measurement frame the board process sends
// equals, byte for byte, the one of the in-process run (the same host and board over a frame link,
// which tests/rt_app/app/test_split_can_host.cpp shows equal to svoc-sim --link L in every sample),
// every exchange is answered, and a candump -l log of the run decodes with cantools and the DBC
// (decode_split_candump.py: every v2 split id of the variant seen, every signal inside its range).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <deque>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "io_drivers/can/can_socket.hpp"
#include "plant_hil/board_emulator/split_board_emulator.hpp"
#include "plant_hil/board_emulator/split_emu.hpp"
#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/app/split_can_host.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/runtime/monotonic.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "tests/support/hil_test_util.hpp"

namespace svoc::test {
namespace {

const std::string kRoot = SVOC_SOURCE_DIR;
const std::string kScenario = kRoot + "/scenarios/hil/fig11_fault_a_0p1_short.toml";

bool IsMeas(std::uint32_t id) {
  return id >= board::core::split_id::kMeasClassic0 && id <= board::core::split_id::kMeasFd;
}
bool Same(const board::CanFrame& a, const board::CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.fd == b.fd && std::memcmp(a.data.data(), b.data.data(), a.len) == 0;
}

struct HostSide {
  app::ParameterTable t = app::LoadParameterTable(kRoot + "/config/svoc.toml");
  sim::Scenario sc = sim::LoadScenario(kScenario, t.controller);
  board::SplitEmuSetup su;
  explicit HostSide(const std::string& link) {
    std::string err;
    EXPECT_TRUE(board::MakeSplitEmuSetup(t, link, 1000.0, &su, &err)) << err;
  }
  std::unique_ptr<app::SplitCanHost> MakeHost() const {
    auto h = std::make_unique<app::SplitCanHost>(control::ControllerKind::kSvoc, t.controller, su.exchange,
                                                 su.emu.board.variant);
    EXPECT_TRUE(h->controller().SetSetpoint(sc.initial).ok());
    return h;
  }
  std::uint64_t samples() const { return static_cast<std::uint64_t>(std::llround(sc.duration_s / t.plant.params.ts_s)); }
};

// The in-process run: the board's measurement frames in order.
std::vector<board::CanFrame> InProcess(const HostSide& hs) {
  struct Direct final : board::SplitBoardTransport {
    app::SplitCanHost* host;
    std::deque<board::CanFrame> to_board;
    std::vector<board::CanFrame> meas;
    void Send(const board::CanFrame& f) noexcept override {
      if (IsMeas(f.id)) meas.push_back(f);
      const app::SplitHostTx& tx = host->OnFrame(f);
      for (int j = 0; j < tx.n; ++j) to_board.push_back(tx.frames[j]);
    }
    bool Receive(board::CanFrame* f) noexcept override {
      if (to_board.empty()) return false;
      *f = to_board.front();
      to_board.pop_front();
      return true;
    }
    void WaitReadable(std::int64_t) noexcept override {}
  };
  auto host = hs.MakeHost();
  sim::ScenarioPlant plant(hs.sc, hs.t.plant.params, hs.t.plant.solver.kind);
  sim::GridEventPlayer events(hs.sc);
  Direct link;
  link.host = host.get();
  board::SplitBoardEmulator emu(plant.plant(), link, hs.su.emu);
  for (std::uint64_t k = 0; k < hs.samples(); ++k) {
    events.Apply(static_cast<double>(k) * hs.t.plant.params.ts_s, plant.plant().grid());
    (void)emu.RunSample();
  }
  return link.meas;
}

void RunOverVcan(const std::string& link) {
  HostSide hs(link);
  const std::vector<board::CanFrame> want = InProcess(hs);
  ASSERT_FALSE(want.empty());
  const std::string dir = TmpDir("split_" + std::string(hs.su.link.bus.kind == board::LinkKind::kFd ? "fd" : "classic"));
  for (const auto& e : std::filesystem::directory_iterator(dir)) std::filesystem::remove(e.path());
  io::CanSocket sock;
  io::CanSocketConfig cc;
  cc.ifname = "vcan0";
  cc.fd = true;
  std::string err;
  ASSERT_TRUE(sock.Open(cc, &err)) << err;
  Child dump = Spawn({"/bin/sh", "-c", "cd '" + dir + "' && exec candump -l vcan0"}, dir + "/candump.out");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // candump bound before the first frame
  auto host = hs.MakeHost();
  Child emu = Spawn({SVOC_BOARD_EMU_BIN, "--config", kRoot + "/config/svoc.toml", "-s", kScenario, "--can", "vcan0",
                     "--mode", "split", "--link", link, "--wait-ms", "20000"},
                    dir + "/emu.out");
  std::vector<board::CanFrame> got;
  std::uint64_t tx_dropped = 0;
  std::int64_t idle_since = rt::MonotonicNs();
  while (got.size() < want.size() && rt::MonotonicNs() - idle_since < 60'000'000'000LL) {
    io::CanRxFrame rx;
    const io::CanRxKind k = sock.Receive(&rx);
    if (k != io::CanRxKind::kData) {
      sock.WaitReadable(100'000'000);
      continue;
    }
    idle_since = rt::MonotonicNs();
    if (IsMeas(rx.frame.id)) got.push_back(rx.frame);
    const app::SplitHostTx& tx = host->OnFrame(rx.frame);
    for (int j = 0; j < tx.n; ++j)
      if (!sock.Send(tx.frames[j])) ++tx_dropped;
  }
  const int rc = Wait(emu);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  kill(dump.pid, SIGTERM);
  (void)Wait(dump);
  EXPECT_EQ(rc, 0) << Slurp(emu.log);
  EXPECT_EQ(tx_dropped, 0u);
  ASSERT_EQ(got.size(), want.size()) << Slurp(emu.log);
  std::size_t first = got.size();
  for (std::size_t j = 0; j < got.size() && first == got.size(); ++j)
    if (!Same(got[j], want[j])) first = j;
  EXPECT_EQ(first, got.size()) << "measurement frame " << first << " of " << got.size() << " differs";
  std::printf("%s over vcan0: %zu measurement frames equal to the in-process run's, %llu exchanges\n%s", link.c_str(),
              got.size(), static_cast<unsigned long long>(host->exchanges()), Slurp(emu.log).c_str());
  // The candump log decodes with cantools and the DBC.
  std::string log;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().rfind("candump-", 0) == 0) log = e.path().string();
  ASSERT_FALSE(log.empty()) << Slurp(dir + "/candump.out");
  const std::string cmd = std::string(SVOC_CANTOOLS_PYTHON) + " " + kRoot + "/tests/system/decode_split_candump.py " +
                          kRoot + "/io_drivers/board/svoc_board.dbc " + log + " " +
                          (hs.su.link.bus.kind == board::LinkKind::kFd ? "fd" : "classic") + " > " + dir +
                          "/decode.out 2>&1";
  const int drc = std::system(cmd.c_str());
  std::printf("%s", Slurp(dir + "/decode.out").c_str());
  EXPECT_EQ(drc, 0) << Slurp(dir + "/decode.out");
}

TEST(SplitHil, OverVcanCanFdOneFiveTheBoardProcessSendsWhatTheInProcessRunSendsAndTheCandumpLogDecodes) {
  RunOverVcan("canfd:1M/5M");
}

TEST(SplitHil, OverVcanClassicCanOneMegabitTheBoardProcessSendsWhatTheInProcessRunSendsAndTheCandumpLogDecodes) {
  RunOverVcan("can:1M");
}

}  // namespace
}  // namespace svoc::test
