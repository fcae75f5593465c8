// svoc-rt's half of the split control on CAN (rt_app/app/split_can_host.hpp) against the board
// emulator's split mode (plant_hil/board_emulator/split_board_emulator.hpp) over an in-process CAN
// frame link (the host kernel has no CAN; the same frames cross vcan0 in the VM tests), compared
// sample by sample with the simulator's link model (rt_app/sim/split_bench.hpp) on the same scenario
// plant: the HIL's board applies what the simulator's board applies. Label integration (a plant each).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <string>

#include "io_drivers/board/split_budget.hpp"
#include "plant_hil/board_emulator/split_board_emulator.hpp"
#include "plant_hil/board_emulator/split_emu.hpp"
#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/app/split_can_host.hpp"
#include "rt_app/app/split_rt_loop.hpp"
#include "rt_app/param_table/param_table.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/sim/split_bench.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::app {
namespace {

// The host answers inside the board's send; its frames reach the board at the board's next poll.
struct DirectLink final : board::SplitBoardTransport {
  SplitCanHost* host;
  std::deque<board::CanFrame> to_board;
  std::uint64_t frames_up = 0;
  explicit DirectLink(SplitCanHost* h) : host(h) {}
  void Send(const board::CanFrame& f) noexcept override {
    ++frames_up;
    const SplitHostTx& tx = host->OnFrame(f);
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

struct Compare {
  std::uint64_t samples = 0, first_diff = ~0ull, gate_diffs = 0;
  double max_du_v = 0.0;
  std::uint64_t sim_exchanges = 0, hil_exchanges = 0, hil_waits_timed_out = 0, hil_references = 0;
  std::uint64_t due_references = 0;  // exchanges k whose reference is handed over by the end (k + D - 1 < samples)
  bool sim_gates = false, hil_gates = false;
};

// t_end_s 0: the whole scenario.
Compare RunBoth(const std::string& link, const std::string& scenario, double t_end_s) {
  const ParameterTable t = LoadParameterTable(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  const sim::Scenario sc =
      sim::LoadScenario(std::string(SVOC_SOURCE_DIR) + "/scenarios/paper/" + scenario + ".toml", t.controller);
  const control::ControllerKind kind = control::ControllerKind::kSvoc;
  // The simulator's link model.
  sim::SplitLinkOptions so;
  std::string err;
  EXPECT_TRUE(board::ParseLinkSpec(link, &so.link, &err)) << err;
  so.link.bus.max_load = t.split.max_load;
  so.hold_exchanges = t.split.hold_exchanges;
  so.host_allowance_s = t.split.host_allowance_s;
  sim::SplitBench bench(kind, t.controller, so);
  EXPECT_TRUE(bench.controller().SetSetpoint(sc.initial).ok());
  sim::ScenarioPlant plant_a(sc, t.plant.params, plant::PlantSolverKind::kArkode);
  // The HIL: svoc-board-emu --mode split's set-up, svoc-rt's host half.
  board::SplitEmuSetup su;
  EXPECT_TRUE(board::MakeSplitEmuSetup(t, link, 1000.0, &su, &err)) << err;
  SplitCanHost host(kind, t.controller, su.exchange, su.emu.board.variant);
  EXPECT_TRUE(host.controller().SetSetpoint(sc.initial).ok());
  sim::ScenarioPlant plant_b(sc, t.plant.params, plant::PlantSolverKind::kArkode);
  sim::GridEventPlayer events(sc);
  DirectLink wire(&host);
  board::SplitBoardEmulator emu(plant_b.plant(), wire, su.emu);
  Compare c;
  const auto n = static_cast<std::uint64_t>(std::llround((t_end_s > 0.0 ? t_end_s : sc.duration_s) / t.plant.params.ts_s));
  for (std::uint64_t k = 0; k < n; ++k) {
    const plant::PlantMeasurements m = plant_a.Measure();
    const plant::PlantInputs pa = bench.Step(k, m);
    (void)plant_a.Step(pa);
    events.Apply(static_cast<double>(k) * t.plant.params.ts_s, plant_b.plant().grid());
    (void)emu.RunSample();
    const board::core::SplitBoardOutput& o = emu.board().output();
    if (pa.gates_enabled != o.gates_enabled) ++c.gate_diffs;
    c.sim_gates = pa.gates_enabled;
    c.hil_gates = o.gates_enabled;
    for (int x = 0; x < 3; ++x) {
      const double du = std::abs(pa.u_inv_v[static_cast<std::size_t>(x)] - static_cast<double>(o.u_leg_v[x]));
      if (du != 0.0 && c.first_diff == ~0ull) c.first_diff = k;
      c.max_du_v = std::max(c.max_du_v, du);
    }
    ++c.samples;
  }
  c.sim_exchanges = bench.stats().exchanges;
  c.hil_exchanges = host.exchanges();
  c.hil_waits_timed_out = emu.stats().waits_timed_out;
  c.hil_references = emu.board().decoder().counters().references;
  for (std::uint64_t k = 0; k < n; k += static_cast<std::uint64_t>(su.exchange.divider))
    if (k + static_cast<std::uint64_t>(su.exchange.delay_samples) - 1 < n) ++c.due_references;
  std::printf("%s %s: %llu samples, exchanges sim %llu / hil %llu, references in %llu (due %llu), first difference at "
              "sample %lld, max |du| %.3g V, gate differences %llu\n",
              link.c_str(), scenario.c_str(), (unsigned long long)c.samples, (unsigned long long)c.sim_exchanges,
              (unsigned long long)c.hil_exchanges, (unsigned long long)c.hil_references, (unsigned long long)c.due_references,
              c.first_diff == ~0ull ? -1LL : (long long)c.first_diff, c.max_du_v, (unsigned long long)c.gate_diffs);
  return c;
}

void ExpectBitIdentical(const Compare& c) {
  // The board's leg voltages and gates equal the simulator's in every sample (float32 values
  // widened: exact equality), every exchange answered in lock-step, the gates on by the end.
  EXPECT_EQ(c.first_diff, ~0ull) << "first difference at sample " << c.first_diff;
  EXPECT_EQ(c.max_du_v, 0.0);
  EXPECT_EQ(c.gate_diffs, 0u);
  EXPECT_EQ(c.hil_exchanges, c.sim_exchanges);
  EXPECT_EQ(c.hil_references, c.due_references);
  EXPECT_EQ(c.hil_waits_timed_out, 0u);
  EXPECT_TRUE(c.hil_gates);
  EXPECT_TRUE(c.sim_gates);
}

TEST(SplitCanHost, TheHilOverCanFdOneFiveAppliesWhatTheSimulatorAppliesBitForBit) {
  ExpectBitIdentical(RunBoth("canfd:1M/5M", "fig11_fault_a_0p1", 0.0));
}

TEST(SplitCanHost, TheHilOverClassicCanOneMegabitAppliesWhatTheSimulatorAppliesBitForBit) {
  ExpectBitIdentical(RunBoth("can:1M", "fig11_fault_a_0p1", 0.0));
}

// A frame ring of fixed size (no heap): the exchange path under the allocation guard.
struct RingLink final : board::SplitBoardTransport {
  SplitCanHost* host;
  board::CanFrame ring[64];
  int head = 0, n = 0;
  explicit RingLink(SplitCanHost* h) : host(h) {}
  void Send(const board::CanFrame& f) noexcept override {
    const SplitHostTx& tx = host->OnFrame(f);
    for (int j = 0; j < tx.n && n < 64; ++j) ring[(head + n++) % 64] = tx.frames[j];
  }
  bool Receive(board::CanFrame* f) noexcept override {
    if (n == 0) return false;
    *f = ring[head];
    head = (head + 1) % 64;
    --n;
    return true;
  }
  void WaitReadable(std::int64_t) noexcept override {}
};

TEST(SplitCanHost, TheExchangePathOfHostAndBoardMakesNoHeapCallsOverTwentyThousandSamples) {
  const ParameterTable t = LoadParameterTable(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  const sim::Scenario sc =
      sim::LoadScenario(std::string(SVOC_SOURCE_DIR) + "/scenarios/paper/fig11_fault_a_0p1.toml", t.controller);
  for (const char* link : {"canfd:1M/5M", "can:1M"}) {
    board::SplitEmuSetup su;
    std::string err;
    ASSERT_TRUE(board::MakeSplitEmuSetup(t, link, 1000.0, &su, &err)) << err;
    SplitCanHost host(control::ControllerKind::kSvoc, t.controller, su.exchange, su.emu.board.variant);
    ASSERT_TRUE(host.controller().SetSetpoint(sc.initial).ok());
    sim::ScenarioPlant plant(sc, t.plant.params, plant::PlantSolverKind::kArkode);
    RingLink wire(&host);
    board::SplitBoardEmulator emu(plant.plant(), wire, su.emu);
    for (int k = 0; k < 2000; ++k) (void)emu.RunSample();  // start-up outside the guard
    std::size_t calls = 0;
    {
      test::MallocGuard guard;
      for (int k = 0; k < 20000; ++k) (void)emu.RunSample();
      calls = guard.Count();
    }
    EXPECT_EQ(calls, 0u) << link;
    EXPECT_GT(host.exchanges(), 20000u / static_cast<unsigned>(su.exchange.divider)) << link;
    EXPECT_EQ(emu.stats().waits_timed_out, 0u) << link;
  }
}

// Two threads: a frame queue each way.
struct Queue {
  std::mutex mu;
  std::condition_variable cv;
  std::deque<board::CanFrame> q;
  void Push(const board::CanFrame& f) {
    {
      std::lock_guard<std::mutex> l(mu);
      q.push_back(f);
    }
    cv.notify_all();
  }
  bool Pop(board::CanFrame* f) {
    std::lock_guard<std::mutex> l(mu);
    if (q.empty()) return false;
    *f = q.front();
    q.pop_front();
    return true;
  }
  void Wait(std::int64_t ns) {
    std::unique_lock<std::mutex> l(mu);
    cv.wait_for(l, std::chrono::nanoseconds(ns), [this] { return !q.empty(); });
  }
};
struct BoardEnd final : board::SplitBoardTransport {
  Queue *up, *down;
  std::vector<board::CanFrame> meas;
  void Send(const board::CanFrame& f) noexcept override {
    if (f.id >= board::core::split_id::kMeasClassic0 && f.id <= board::core::split_id::kMeasFd) meas.push_back(f);
    up->Push(f);
  }
  bool Receive(board::CanFrame* f) noexcept override { return down->Pop(f); }
  void WaitReadable(std::int64_t ns) noexcept override { down->Wait(ns); }
};
struct HostEnd final : SplitFrameLink {
  Queue *up, *down;
  bool Send(const board::CanFrame& f) noexcept override {
    down->Push(f);
    return true;
  }
  bool Receive(board::CanFrame* f) noexcept override { return up->Pop(f); }
  void WaitReadable(std::int64_t ns) noexcept override { up->Wait(ns); }
};

// svoc-rt --link's loop (SplitRtLoop) in its own thread against the board emulator over frame queues:
// the board's leg voltages equal those of the simulator's link model in every sample, and the loop
// ends by itself once the last exchange of the scenario is answered.
TEST(SplitCanHost, SvocRtsSplitLoopInItsOwnThreadDrivesTheBoardExactlyAsTheSimulatorDoes) {
  const ParameterTable t = LoadParameterTable(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  const sim::Scenario sc = sim::LoadScenario(std::string(SVOC_SOURCE_DIR) + "/scenarios/hil/fig11_fault_a_0p1_short.toml",
                                             t.controller);
  const std::string link = "canfd:1M/5M";
  const auto n = static_cast<std::uint64_t>(std::llround(sc.duration_s / t.plant.params.ts_s));
  sim::SplitLinkOptions so;
  std::string err;
  ASSERT_TRUE(board::ParseLinkSpec(link, &so.link, &err)) << err;
  so.link.bus.max_load = t.split.max_load;
  so.hold_exchanges = t.split.hold_exchanges;
  so.host_allowance_s = t.split.host_allowance_s;
  sim::SplitBench bench(control::ControllerKind::kSvoc, t.controller, so);
  ASSERT_TRUE(bench.controller().SetSetpoint(sc.initial).ok());
  sim::ScenarioPlant plant_a(sc, t.plant.params, plant::PlantSolverKind::kArkode);
  board::SplitEmuSetup su;
  ASSERT_TRUE(board::MakeSplitEmuSetup(t, link, 5000.0, &su, &err)) << err;
  SplitCanHost host(control::ControllerKind::kSvoc, t.controller, su.exchange, su.emu.board.variant);
  ASSERT_TRUE(host.controller().SetSetpoint(sc.initial).ok());
  Queue up, down;
  HostEnd he;
  he.up = &up;
  he.down = &down;
  SplitRtLoop loop(host, he, &sc, t.plant.params.ts_s, n, 20'000'000'000LL);
  int loop_rc = -1;
  std::thread th([&] { loop_rc = loop.Run(); });
  sim::ScenarioPlant plant_b(sc, t.plant.params, plant::PlantSolverKind::kArkode);
  sim::GridEventPlayer events(sc);
  BoardEnd be;
  be.up = &up;
  be.down = &down;
  board::SplitBoardEmulator emu(plant_b.plant(), be, su.emu);
  std::uint64_t diffs = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const plant::PlantInputs pa = bench.Step(k, plant_a.Measure());
    (void)plant_a.Step(pa);
    events.Apply(static_cast<double>(k) * t.plant.params.ts_s, plant_b.plant().grid());
    (void)emu.RunSample();
    const board::core::SplitBoardOutput& o = emu.board().output();
    for (int x = 0; x < 3; ++x)
      if (pa.u_inv_v[static_cast<std::size_t>(x)] != static_cast<double>(o.u_leg_v[x])) ++diffs;
    if (pa.gates_enabled != o.gates_enabled) ++diffs;
  }
  th.join();
  EXPECT_EQ(loop_rc, 0);
  EXPECT_FALSE(loop.stats().idle_timeout);
  EXPECT_EQ(diffs, 0u);
  EXPECT_EQ(emu.stats().waits_timed_out, 0u);
  EXPECT_EQ(host.exchanges(), bench.stats().exchanges);
  std::printf("%s: %llu samples, %llu exchanges, %llu frames in / %llu out, differences %llu\n", link.c_str(),
              (unsigned long long)n, (unsigned long long)host.exchanges(), (unsigned long long)loop.stats().frames_rx,
              (unsigned long long)loop.stats().frames_tx, (unsigned long long)diffs);
}

}  // namespace
}  // namespace svoc::app
