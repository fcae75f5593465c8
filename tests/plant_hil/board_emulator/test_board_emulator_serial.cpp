// Controller serial front end <-> pty pair <-> serial board emulator <-> plant, lock-step (label
// unit: a pty needs no special kernel). Equal to the in-process run through the serial codec's
// quantisation (incl. the round-robin AUX telemetry); gates disabled when the controller stops.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <array>
#include <cmath>
#include <thread>
#include <vector>

#include "io_drivers/serial/serial_frontend.hpp"
#include "plant_hil/board_emulator/board_emulator.hpp"
#include "plant_hil/board_emulator/serial_board_link.hpp"

namespace svoc::board {
namespace {

io::Command Law(const io::Measurement& m) {
  io::Command c;
  c.sample = m.sample;
  for (std::size_t k = 0; k < 3; ++k) c.v_inv_ref_v[k] = 1.05 * m.v_grid_v[k];
  c.gates_enabled = m.sample >= 5;
  return c;
}

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    grantpt(master);
    unlockpt(master);
    slave = ptsname(master);
  }
};

TEST(BoardEmulatorSerial, LockStepLoopOverAPtyMatchesTheInProcessQuantisedRun) {
  constexpr int kSamples = 1500;
  Pty pty;
  plant::Plant plant(plant::PlantParams{});
  SerialBoardLink link({"", pty.master, 5000000});
  BoardEmulatorConfig ec;
  BoardEmulator emu(plant, link, ec);
  std::string err;
  ASSERT_TRUE(emu.Open(&err)) << err;
  io::SerialFrontEndConfig fc;
  fc.device = pty.slave;
  io::SerialFrontEnd fe(fc);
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
  EXPECT_FALSE(emu.logic().latched());
  EXPECT_EQ(fe.stats().decode_errors, 0u);
  EXPECT_EQ(link.decode_stats().rejected(), 0u);

  plant::Plant ref(plant::PlantParams{});
  BoardLogic logic(ec.logic);
  SerialEncoder enc;
  SerialDecoder dec;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  double max_diff = 0.0, max_i = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const plant::PlantMeasurements pm = ref.Measure();
    MeasPayload mp;
    mp.sample = static_cast<std::uint32_t>(k);
    mp.values() = pm.values();
    Decoded d;
    const std::size_t n = enc.EncodeMeasurement(mp, w.data());
    for (std::size_t i = 0; i < n; ++i) dec.Push(w[i], &d);
    const MeasPayload got = d.meas;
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
    const std::size_t nc = enc.EncodeCommand(cp, w.data());
    for (std::size_t i = 0; i < nc; ++i) dec.Push(w[i], &d);
    logic.OnCommand(d.cmd);
    const BoardOutput o = logic.EndSample();
    ref.Step(plant::PlantInputs{o.u_leg_v, o.gates_enabled});
    for (std::size_t p = 0; p < 3; ++p) {
      max_diff = std::max(max_diff, std::fabs(got.i_inv_a[p] - hil_i[static_cast<std::size_t>(k)][p]));
      max_i = std::max(max_i, std::fabs(got.i_inv_a[p]));
    }
  }
  EXPECT_GT(max_i, 1.0);
  EXPECT_LE(max_diff, scale::kCurrentA);
  std::printf("lock-step over a pty: %d samples, max |i| %.2f A, max HIL - in-process %.4f A\n", kSamples, max_i,
              max_diff);
}

TEST(BoardEmulatorSerial, GatesDisabledWhenTheControllerStopsSending) {
  Pty pty;
  plant::Plant plant(plant::PlantParams{});
  SerialBoardLink link({"", pty.master, 5000000});
  BoardEmulatorConfig ec;
  ec.command_wait_ns = 5000000;
  BoardEmulator emu(plant, link, ec);
  std::string err;
  ASSERT_TRUE(emu.Open(&err)) << err;
  io::SerialFrontEndConfig fc;
  fc.device = pty.slave;
  io::SerialFrontEnd fe(fc);
  ASSERT_TRUE(fe.Open(&err)) << err;
  std::thread board([&] {
    for (int k = 0; k < 110; ++k) emu.RunSample();
  });
  io::Measurement m;
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(fe.WaitReadable(5000000000));
    ASSERT_TRUE(fe.Read(&m));
    fe.Write(Law(m));
  }
  board.join();
  EXPECT_TRUE(emu.logic().latched());
  EXPECT_TRUE(emu.logic().status() & status::kTripCmdTimeout);
  for (int tries = 0; tries < 50 && fe.link_stats().faults_rx == 0; ++tries) {
    fe.WaitReadable(20000000);
    fe.Read(&m);
  }
  EXPECT_GE(fe.link_stats().faults_rx, 1u);
  EXPECT_EQ(fe.link_stats().last_fault.code, FaultCode::kCmdTimeout);
}

}  // namespace
}  // namespace svoc::board
