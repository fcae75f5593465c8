// The board's split mode against the virtual plant (plant_hil/board_emulator/split_board_emulator.hpp)
// with a host made of protocol v2's codec (label unit, no sockets): over an in-memory loopback with
// the host in its own thread, the lock-step run equals the in-process run (the host answering inside
// the board's send) bit for bit; the host sees the v2 heartbeat; when the host stops answering, the
// reference goes stale, the gates go off and the board trips and reports it.
#include <gtest/gtest.h>

#include <atomic>
#include <complex>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "io_drivers/board/split_can.hpp"
#include "plant_hil/board_emulator/split_board_emulator.hpp"

namespace svoc::board {
namespace {

constexpr std::uint32_t kDiv = 8;
constexpr float kKpV = 0.25f;

// The host: answers measurement k with V* = the grid voltage's phasor turned forward to k + D, A = 0,
// s = 1, gates from exchange 10 on; a v2 controller heartbeat every 25 exchanges (10 ms).
struct Host {
  core::SplitDecoder dec{};
  core::SplitEncoder enc{};
  CanEncoder hb_enc;
  CanDecoder hb_dec;
  core::SplitVariant variant = core::SplitVariant::kFd;
  std::uint64_t measurements = 0, board_hb_v2 = 0, faults = 0;
  FaultCode last_fault = FaultCode::kNone;
  std::uint64_t answer_until = ~0ull;  // exchanges answered: k < answer_until
  std::uint32_t delay = 4;             // D: the reference of exchange k is valid from k + D

  // A frame from the board; returns the frames to send back.
  std::vector<CanFrame> OnFrame(const CanFrame& f) {
    std::vector<CanFrame> out;
    if (f.id < core::split_id::kRefClassic0) {
      Decoded d;
      if (hb_dec.Decode(f, &d) == DecodeResult::kOk) {
        if (d.kind == MsgKind::kBoardHeartbeat && d.hb.proto_version == 2 && d.hb.link_mode == LinkMode::kSplitFd)
          ++board_hb_v2;
        if (d.kind == MsgKind::kFault) {
          ++faults;
          last_fault = d.fault.code;
        }
      }
      return out;
    }
    if (dec.OnFrame(FromCanFrame(f)) != core::SplitRx::kMeasurement) return out;
    const core::SplitMeasurement& m = dec.measurement();
    ++measurements;
    if (m.k % (25 * kDiv) == 0) {
      CanFrame hb;
      hb_enc.EncodeHeartbeat(HeartbeatPayload{NodeState::kRunning, kProtocolVersionSplit, m.k / 20, 0,
                                              LinkMode::kSplitFd},
                             false, &hb);
      out.push_back(hb);
    }
    if (m.k / kDiv >= answer_until) return out;
    core::SplitReference r;
    r.valid_from = m.k + delay;
    r.omega_rad_s = 314.15927f;
    const std::complex<float> turn = std::polar(1.0f, r.omega_rad_s * 50e-6f * static_cast<float>(delay));
    for (int x = 0; x < 3; ++x) {
      const std::complex<float> v = std::complex<float>(m.v_grid[x].re, m.v_grid[x].im) * turn;
      r.ph[x] = {v.real(), v.imag(), 0.0f, 0.0f, kKpV};
    }
    r.gate_enable = m.k / kDiv >= 10;
    core::SplitFrame sf[core::kSplitRefFrames];
    const int n = enc.EncodeReference(r, kKpV, variant, sf);
    for (int j = 0; j < n; ++j) out.push_back(ToCanFrame(sf[j]));
    return out;
  }
};

// In-process: the host answers inside the board's Send.
struct DirectLink final : SplitBoardTransport {
  Host* host;
  std::deque<CanFrame> to_board;
  explicit DirectLink(Host* h) : host(h) {}
  void Send(const CanFrame& f) noexcept override {
    for (const CanFrame& r : host->OnFrame(f)) to_board.push_back(r);
  }
  bool Receive(CanFrame* f) noexcept override {
    if (to_board.empty()) return false;
    *f = to_board.front();
    to_board.pop_front();
    return true;
  }
  void WaitReadable(std::int64_t) noexcept override {}
};

// Two threads: a queue each way.
struct Queue {
  std::mutex mu;
  std::condition_variable cv;
  std::deque<CanFrame> q;
  void Push(const CanFrame& f) {
    {
      std::lock_guard<std::mutex> l(mu);
      q.push_back(f);
    }
    cv.notify_all();
  }
  bool Pop(CanFrame* f) {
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
struct LoopbackLink final : SplitBoardTransport {
  Queue* to_host;
  Queue* to_board;
  void Send(const CanFrame& f) noexcept override { to_host->Push(f); }
  bool Receive(CanFrame* f) noexcept override { return to_board->Pop(f); }
  void WaitReadable(std::int64_t ns) noexcept override { to_board->Wait(ns); }
};

struct Trace {
  std::vector<std::array<double, 3>> i, u;
  std::vector<int> gates;
};

SplitBoardEmulatorConfig Cfg(std::int64_t wait_ns = 2000000000, std::uint32_t d = 4) {
  SplitBoardEmulatorConfig c;
  c.board.divider = kDiv;
  c.board.variant = core::SplitVariant::kFd;
  c.board.kp_v = kKpV;
  c.reference_delay_samples = d;
  c.reference_wait_ns = wait_ns;
  return c;
}

void Record(Trace* t, const plant::Plant& p, const SplitBoardEmulator& emu) {
  const auto m = p.Measure();
  t->i.push_back(m.i_inv_a);
  const auto& o = emu.board().output();
  t->u.push_back({o.u_leg_v[0], o.u_leg_v[1], o.u_leg_v[2]});
  t->gates.push_back(o.gates_enabled ? 1 : 0);
}

constexpr int kSamples = 2400;  // 120 ms: the QSGs settle, then 95 ms with the gates on

TEST(SplitBoardEmulator, LockStepOverALoopbackWithTheHostInItsOwnThreadEqualsTheInProcessRunBitForBit) {
  Trace direct, loop;
  {
    plant::Plant plant(plant::PlantParams{});
    Host host;
    DirectLink link(&host);
    SplitBoardEmulator emu(plant, link, Cfg());
    for (int k = 0; k < kSamples; ++k) {
      ASSERT_EQ(emu.RunSample(), plant::StepStatus::kOk) << k;
      Record(&direct, plant, emu);
    }
    EXPECT_EQ(emu.stats().waits_timed_out, 0u);
    EXPECT_FALSE(emu.board().core().latched());
    EXPECT_EQ(direct.gates.back(), 1);
  }
  plant::Plant plant(plant::PlantParams{});
  Queue to_host, to_board;
  LoopbackLink link;
  link.to_host = &to_host;
  link.to_board = &to_board;
  Host host;
  std::atomic<bool> done{false};
  std::thread host_thread([&] {
    CanFrame f;
    while (!done.load()) {
      if (!to_host.Pop(&f)) {
        to_host.Wait(1000000);
        continue;
      }
      for (const CanFrame& r : host.OnFrame(f)) to_board.Push(r);
    }
  });
  SplitBoardEmulator emu(plant, link, Cfg());
  for (int k = 0; k < kSamples; ++k) {
    ASSERT_EQ(emu.RunSample(), plant::StepStatus::kOk) << k;
    Record(&loop, plant, emu);
  }
  done = true;
  host_thread.join();
  EXPECT_EQ(emu.stats().waits_timed_out, 0u);
  EXPECT_EQ(emu.board().decoder().counters().references, static_cast<std::uint32_t>((kSamples - 1) / kDiv + 1));
  EXPECT_EQ(emu.board().decoder().counters().rejected(), 0u);
  EXPECT_GT(emu.stats().heartbeats_rx, 0u);
  EXPECT_EQ(emu.stats().heartbeats_wrong_mode, 0u);
  EXPECT_GT(host.board_hb_v2, 0u);
  EXPECT_FALSE(emu.board().core().latched());
  int diff = 0;
  for (int k = 0; k < kSamples; ++k)
    if (direct.i[k] != loop.i[k] || direct.u[k] != loop.u[k] || direct.gates[k] != loop.gates[k]) ++diff;
  EXPECT_EQ(diff, 0) << "samples differing between the in-process and the loopback run";
  // The gates came on with the first reference asking for them (exchange 10, valid from 84).
  EXPECT_EQ(loop.gates[83], 0);
  EXPECT_EQ(loop.gates[84], 1);
}

TEST(SplitBoardEmulator, WhenTheHostStopsAnsweringTheGatesGoOffAtTheHoldLimitAndTheBoardTripsAndReportsIt) {
  plant::Plant plant(plant::PlantParams{});
  Host host;
  host.answer_until = 100;  // the last reference: exchange 99, valid from 796
  DirectLink link(&host);
  SplitBoardEmulator emu(plant, link, Cfg(1000000));  // 1 ms lock-step wait (no answer comes)
  std::vector<int> gates;
  for (int k = 0; k < 1000; ++k) {
    ASSERT_EQ(emu.RunSample(), plant::StepStatus::kOk) << k;
    gates.push_back(emu.board().output().gates_enabled ? 1 : 0);
  }
  const std::uint64_t hold = emu.board().config().split.max_hold_samples;  // 64
  EXPECT_EQ(gates[796 + hold], 1);
  EXPECT_EQ(gates[796 + hold + 1], 0);  // stale: sample - n0 > hold
  EXPECT_TRUE(emu.board().core().latched());
  EXPECT_TRUE(emu.board().core().status() & core::status::kTripCmdTimeout);
  EXPECT_GE(host.faults, 1u);
  EXPECT_EQ(host.last_fault, FaultCode::kCmdTimeout);
  EXPECT_GT(emu.stats().waits_timed_out, 0u);
}

// D = 20 > the exchange period of 8 samples: two references are pending at a time and each takes
// over at its own n0 (the lock-step waits for exchange k's at k + 20).
TEST(SplitBoardEmulator, ThePipelinedExchangeWithALatencyAboveTheExchangePeriodRunsWithoutTimeouts) {
  plant::Plant plant(plant::PlantParams{});
  Host host;
  host.delay = 20;
  DirectLink link(&host);
  SplitBoardEmulator emu(plant, link, Cfg(1000000, 20));
  std::vector<int> gates;
  for (int k = 0; k < 400; ++k) {
    ASSERT_EQ(emu.RunSample(), plant::StepStatus::kOk) << k;
    gates.push_back(emu.board().output().gates_enabled ? 1 : 0);
  }
  EXPECT_EQ(emu.stats().waits_timed_out, 0u);
  EXPECT_EQ(emu.board().split().references(), 50u);
  EXPECT_EQ(gates[99], 0);
  EXPECT_EQ(gates[100], 1);  // exchange 10 (k = 80) asked for the gates, valid from 100
  EXPECT_EQ(emu.board().split().stale_samples(), 20u);  // only samples 0 .. 19, before the first n0
  EXPECT_FALSE(emu.board().core().latched());
}

}  // namespace
}  // namespace svoc::board
