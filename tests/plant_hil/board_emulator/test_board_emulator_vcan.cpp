// Controller front end <-> vcan0 <-> board emulator <-> virtual plant, lock-step (label vcan).
// The loop over vcan must reproduce, sample for sample, an in-process run of the same plant with the
// same control law fed through the protocol's quantisation (the codec round trip); and the board must
// disable the gates when the controller stops sending.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/can/can_frontend.hpp"
#include "plant_hil/board_emulator/board_emulator.hpp"
#include "plant_hil/board_emulator/can_board_link.hpp"

namespace svoc::board {
namespace {

// A simple open-loop law: leg voltage = 1.05 x the measured grid voltage (pushes a few A).
io::Command Law(const io::Measurement& m) {
  io::Command c;
  c.sample = m.sample;
  for (int k = 0; k < 3; ++k) c.v_inv_ref_v[static_cast<std::size_t>(k)] = 1.05 * m.v_grid_v[static_cast<std::size_t>(k)];
  c.gates_enabled = m.sample >= 5;
  return c;
}

plant::PlantParams Params() { return plant::PlantParams{}; }

struct Quantiser {  // the protocol's quantisation, through the codec itself
  CanEncoder enc;
  CanDecoder dec;
  MeasPayload Meas(const MeasPayload& in, Variant v) {
    std::array<CanFrame, 4> f{};
    const int n = enc.EncodeMeasurement(in, v, f.data());
    Decoded d;
    for (int k = 0; k < n; ++k) dec.Decode(f[static_cast<std::size_t>(k)], &d);
    return d.meas;
  }
  CommandPayload Cmd(const CommandPayload& in, Variant v) {
    CanFrame f;
    enc.EncodeCommand(in, v, &f);
    Decoded d;
    dec.Decode(f, &d);
    return d.cmd;
  }
};

class BoardEmulatorVcan : public ::testing::TestWithParam<Variant> {};

TEST_P(BoardEmulatorVcan, LockStepLoopMatchesTheInProcessQuantisedRun) {
  const Variant v = GetParam();
  constexpr int kSamples = 1500;
  plant::Plant plant(Params());
  CanBoardLink link({"vcan0", v});
  BoardEmulatorConfig ec;
  BoardEmulator emu(plant, link, ec);
  std::string err;
  ASSERT_TRUE(emu.Open(&err)) << err;
  io::CanFrontEndConfig fc;
  fc.variant = v;
  io::CanFrontEnd fe(fc);
  ASSERT_TRUE(fe.Open(&err)) << err;

  std::vector<std::array<double, 3>> hil_i(kSamples);
  std::thread board([&] {
    for (int k = 0; k < kSamples; ++k) emu.RunSample();
  });
  for (int k = 0; k < kSamples; ++k) {
    io::Measurement m;
    ASSERT_TRUE(fe.WaitReadable(5000000000)) << k;
    ASSERT_TRUE(fe.Read(&m));
    ASSERT_EQ(m.sample, static_cast<std::uint64_t>(k));
    hil_i[static_cast<std::size_t>(k)] = m.i_inv_a;
    fe.Write(Law(m));
  }
  board.join();
  EXPECT_EQ(emu.logic().stats().missed, 0u);
  EXPECT_EQ(emu.logic().stats().commands_ok, static_cast<std::uint64_t>(kSamples));
  EXPECT_FALSE(emu.logic().latched());
  EXPECT_GT(emu.stats().heartbeats_rx, 0u);
  EXPECT_GT(fe.link_stats().heartbeats_rx, 0u);
  EXPECT_EQ(fe.stats().counter_gaps, 0u);
  EXPECT_EQ(fe.stats().decode_errors, 0u);

  // The same loop in process, with the protocol's quantisation and the board's logic.
  plant::Plant ref(Params());
  BoardLogic logic(ec.logic);
  Quantiser q;
  double max_diff = 0.0, max_i = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const plant::PlantMeasurements pm = ref.Measure();
    MeasPayload mp;
    mp.sample = static_cast<std::uint32_t>(k);
    mp.values() = pm.values();
    const MeasPayload got = q.Meas(mp, v);
    logic.BeginSample(static_cast<std::uint64_t>(k), pm.i_inv_a, pm.v_dc_v);
    logic.OnControllerHeartbeat();
    io::Measurement m;
    m.sample = static_cast<std::uint64_t>(k);
    m.v_grid_v = got.v_grid_v;
    const io::Command c = Law(m);
    CommandPayload cp;
    cp.sample = static_cast<std::uint32_t>(k);
    cp.ref = c.v_inv_ref_v;
    cp.gate_enable = c.gates_enabled;
    logic.OnCommand(q.Cmd(cp, v));
    const BoardOutput o = logic.EndSample();
    plant::PlantInputs in;
    in.u_inv_v = o.u_leg_v;
    in.gates_enabled = o.gates_enabled;
    ref.Step(in);
    for (std::size_t p = 0; p < 3; ++p) {
      max_diff = std::max(max_diff, std::fabs(got.i_inv_a[p] - hil_i[static_cast<std::size_t>(k)][p]));
      max_i = std::max(max_i, std::fabs(got.i_inv_a[p]));
    }
  }
  EXPECT_GT(max_i, 1.0);             // the law does push current
  EXPECT_LE(max_diff, scale::kCurrentA);  // identical within one LSB of the current scaling
  std::printf("lock-step over vcan: %d samples, max |i| %.2f A, max HIL - in-process %.4f A\n", kSamples,
              max_i, max_diff);
}

INSTANTIATE_TEST_SUITE_P(ClassicAndFd, BoardEmulatorVcan, ::testing::Values(Variant::kClassic, Variant::kFd),
                         [](const auto& i) { return i.param == Variant::kFd ? "Fd" : "Classic"; });

TEST(BoardEmulatorVcanSafety, GatesDisabledWhenTheControllerStopsSending) {
  plant::Plant plant(Params());
  CanBoardLink link({"vcan0", Variant::kFd});
  BoardEmulatorConfig ec;
  ec.command_wait_ns = 20000000;  // 20 ms per missing command (wall clock)
  BoardEmulator emu(plant, link, ec);
  std::string err;
  ASSERT_TRUE(emu.Open(&err)) << err;
  io::CanFrontEndConfig fc;
  io::CanFrontEnd fe(fc);
  ASSERT_TRUE(fe.Open(&err)) << err;
  constexpr int kRun = 300, kTotal = 310;
  std::thread board([&] {
    for (int k = 0; k < kTotal; ++k) emu.RunSample();
  });
  io::Measurement m;
  for (int k = 0; k < kRun; ++k) {
    ASSERT_TRUE(fe.WaitReadable(5000000000));
    ASSERT_TRUE(fe.Read(&m));
    fe.Write(Law(m));
  }
  // The controller goes silent: the board misses N_miss commands and disables the gates.
  board.join();
  const auto& st = emu.logic().stats();
  EXPECT_EQ(st.missed, static_cast<std::uint64_t>(kTotal - kRun));
  EXPECT_TRUE(emu.logic().latched());
  EXPECT_TRUE(emu.logic().status() & status::kTripCmdTimeout);
  EXPECT_FALSE(emu.logic().status() & status::kGatesEnabled);
  // The controller sees the fault report and the status bits.
  const std::int64_t t_end = 2000000000;
  for (int tries = 0; tries < 100 && fe.link_stats().faults_rx == 0; ++tries) {
    fe.WaitReadable(t_end / 100);
    fe.Read(&m);
  }
  EXPECT_GE(fe.link_stats().faults_rx, 1u);
  EXPECT_EQ(fe.link_stats().last_fault.code, FaultCode::kCmdTimeout);
  EXPECT_TRUE(m.board_status & status::kTripCmdTimeout);
  EXPECT_FALSE(m.board_status & status::kGatesEnabled);
}

}  // namespace
}  // namespace svoc::board
