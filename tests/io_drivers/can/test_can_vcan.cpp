// SocketCAN front end on vcan0 (label vcan: run inside the VM, scripts/vmrun.sh). The test plays the
// board with a second raw socket and the same codec.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <vector>

#include "io_drivers/can/can_frontend.hpp"
#include "io_drivers/can/can_socket.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::io {
namespace {

constexpr const char* kIf = "vcan0";

std::int64_t Mono() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct Board {
  CanSocket sock;
  board::CanEncoder enc;
  board::CanDecoder dec;
  explicit Board(bool fd = true) {
    CanSocketConfig c;
    c.ifname = kIf;
    c.fd = fd;
    std::string err;
    EXPECT_TRUE(sock.Open(c, &err)) << err;
  }
  void SendMeas(std::uint32_t sample, board::Variant v, double i_a = 1.5) {
    board::MeasPayload m;
    m.sample = sample;
    m.i_inv_a = {i_a, -2.5, 0.75};
    m.v_pcc_v = {70.71, -35.36, -35.35};
    m.v_grid_v = {71.0, -35.5, -35.5};
    m.v_dc_v = 200.0;
    m.status = board::status::kGatesEnabled;
    std::array<board::CanFrame, 4> f{};
    const int n = enc.EncodeMeasurement(m, v, f.data());
    for (int k = 0; k < n; ++k) EXPECT_TRUE(sock.Send(f[static_cast<std::size_t>(k)]));
  }
  std::vector<board::Decoded> Receive(int timeout_ms = 100) {
    std::vector<board::Decoded> got;
    CanRxFrame rx;
    for (;;) {
      while (sock.Receive(&rx) == CanRxKind::kData) {
        board::Decoded d;
        if (dec.Decode(rx.frame, &d) == board::DecodeResult::kOk) got.push_back(d);
      }
      if (timeout_ms <= 0 || !sock.WaitReadable(static_cast<std::int64_t>(timeout_ms) * 1000000)) break;
      timeout_ms = 20;
    }
    return got;
  }
};

CanFrontEndConfig Cfg(board::Variant v) {
  CanFrontEndConfig c;
  c.ifname = kIf;
  c.variant = v;
  c.exchange_rate_hz = 20000.0;  // vcan: no bus budget
  return c;
}

class CanVcan : public ::testing::TestWithParam<board::Variant> {};

TEST_P(CanVcan, MeasurementsAndCommandsRoundTrip) {
  const board::Variant v = GetParam();
  CanFrontEnd fe(Cfg(v));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Board b;
  Measurement m;
  EXPECT_FALSE(fe.Read(&m));
  std::vector<board::Decoded> got;
  for (std::uint32_t s = 0; s < 300; ++s) {  // the classic tag wraps at 256
    const std::int64_t t0 = Mono();
    b.SendMeas(s, v, 0.01 * s);
    ASSERT_TRUE(fe.WaitReadable(1000000000)) << s;
    ASSERT_TRUE(fe.Read(&m));
    EXPECT_EQ(m.sample, s);
    EXPECT_NEAR(m.i_inv_a[0], 0.01 * s, 0.001);
    EXPECT_NEAR(m.v_grid_v[2], -35.5, 0.005);
    EXPECT_NEAR(m.v_dc_v, 200.0, 0.005);
    EXPECT_EQ(m.board_status, board::status::kGatesEnabled);
    EXPECT_GE(m.rx_time_ns, t0 - 1000000);  // software stamp on vcan, moved to CLOCK_MONOTONIC
    EXPECT_LE(m.rx_time_ns, Mono() + 1000000);
    Command c;
    c.sample = m.sample;
    c.v_inv_ref_v = {12.34, -56.78, 90.0};
    c.gates_enabled = s > 10;
    ASSERT_TRUE(fe.Write(c));
    // Lock-step: the board waits for the command before its next sample.
    for (const auto& d : b.Receive(s == 299 ? 100 : 0)) got.push_back(d);
  }
  int cmds = 0, hbs = 0;
  for (const auto& d : got) {
    if (d.kind == board::MsgKind::kCommand) {
      const std::uint32_t mask = v == board::Variant::kFd ? 0xFFFFFFFFu : 0xFFu;
      EXPECT_EQ(d.cmd.sample, static_cast<std::uint32_t>(cmds) & mask);
      EXPECT_NEAR(d.cmd.ref[1], -56.78, 0.005);
      EXPECT_EQ(d.cmd.gate_enable, cmds > 10);
      ++cmds;
    }
    if (d.kind == board::MsgKind::kCtrlHeartbeat) ++hbs;
  }
  EXPECT_EQ(cmds, 300);
  EXPECT_GE(hbs, 1);
  EXPECT_EQ(fe.stats().rx, 300u);
  EXPECT_EQ(fe.stats().counter_gaps, 0u);
  EXPECT_EQ(fe.stats().decode_errors, 0u);
  EXPECT_EQ(fe.stats().rx_dropped, 0u);
  EXPECT_GT(fe.socket_stats().sw_stamps + fe.socket_stats().hw_stamps, 0u);
  EXPECT_EQ(b.dec.stats().rejected(), 0u);
}

INSTANTIATE_TEST_SUITE_P(ClassicAndFd, CanVcan, ::testing::Values(board::Variant::kClassic, board::Variant::kFd),
                         [](const auto& i) { return i.param == board::Variant::kFd ? "Fd" : "Classic"; });

TEST(CanVcanFilters, ForeignIdsNeverReachTheFrontEnd) {
  CanFrontEnd fe(Cfg(board::Variant::kFd));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Board b;
  board::CanFrame f;
  f.id = 0x555;
  f.len = 8;
  ASSERT_TRUE(b.sock.Send(f));
  board::CommandPayload c;
  b.enc.EncodeCommand(c, board::Variant::kClassic, &f);  // a command: not for the controller
  ASSERT_TRUE(b.sock.Send(f));
  b.SendMeas(1, board::Variant::kFd);
  ASSERT_TRUE(fe.WaitReadable(1000000000));
  Measurement m;
  ASSERT_TRUE(fe.Read(&m));
  EXPECT_EQ(fe.socket_stats().rx_frames, 1u);  // only the measurement passed the filters
  EXPECT_EQ(fe.link_stats().rx.unknown_id, 0u);
}

TEST(CanVcanErrors, ErrorFramesAreDecodedAndCounted) {
  CanFrontEnd fe(Cfg(board::Variant::kFd));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  // Inject error frames the way a CAN controller driver reports them (canerrsim-style).
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(s, 0);
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(if_nametoindex(kIf));
  ASSERT_EQ(bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  auto inject = [&](canid_t id, std::uint8_t crtl) {
    can_frame f{};
    f.can_id = CAN_ERR_FLAG | id;
    f.len = CAN_ERR_DLC;
    f.data[1] = crtl;
    f.data[6] = 140;
    f.data[7] = 3;
    ASSERT_EQ(write(s, &f, sizeof f), static_cast<ssize_t>(sizeof f));
  };
  inject(CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_PASSIVE);
  inject(CAN_ERR_BUSOFF, 0);
  inject(CAN_ERR_RESTARTED, 0);
  inject(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING);
  inject(CAN_ERR_PROT | CAN_ERR_ACK, 0);
  close(s);
  Measurement m;
  const std::int64_t end = Mono() + 1000000000;
  while (fe.link_stats().error_frames < 5 && Mono() < end) {
    fe.WaitReadable(10000000);
    fe.Read(&m);
  }
  const auto& ls = fe.link_stats();
  EXPECT_EQ(ls.error_frames, 5u);
  EXPECT_EQ(ls.error_passive, 1u);
  EXPECT_EQ(ls.bus_off, 1u);
  EXPECT_EQ(ls.restarted, 1u);
  EXPECT_FALSE(ls.bus_off_now);  // restarted after the bus-off
  EXPECT_EQ(ls.error_warning, 1u);
  EXPECT_EQ(ls.bus_errors, 1u);
  EXPECT_EQ(fe.stats().decode_errors, 0u);
}

TEST(CanVcanErrors, InterfaceDownIsDetectedAndRecovers) {
  CanFrontEnd fe(Cfg(board::Variant::kFd));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  ASSERT_EQ(std::system("ip link set vcan0 down"), 0);
  Measurement m;
  EXPECT_FALSE(fe.Read(&m));
  EXPECT_TRUE(fe.link_stats().link_down);
  Command c;
  EXPECT_FALSE(fe.Write(c));  // ENETDOWN on send: dropped and counted
  EXPECT_GE(fe.stats().tx_dropped, 1u);
  EXPECT_GE(fe.socket_stats().iface_down_events, 1u);
  ASSERT_EQ(std::system("ip link set vcan0 up"), 0);
  Board b;
  b.SendMeas(7, board::Variant::kFd);
  ASSERT_TRUE(fe.WaitReadable(1000000000));
  ASSERT_TRUE(fe.Read(&m));
  EXPECT_FALSE(fe.link_stats().link_down);
  EXPECT_TRUE(fe.Write(c));
}

TEST(CanVcanQueues, KernelDropsAreReportedThroughSoRxqOvfl) {
  CanFrontEndConfig cfg = Cfg(board::Variant::kFd);
  cfg.rcvbuf_bytes = 1;  // the kernel minimum: a few frames
  CanFrontEnd fe(cfg);
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Board b;
  for (std::uint32_t s = 0; s < 2000; ++s) b.SendMeas(s, board::Variant::kFd);
  Measurement m;
  std::uint64_t reads = 0;
  while (fe.WaitReadable(50000000)) reads += fe.Read(&m) ? 1 : 0;
  // The kernel reports the socket's drop count with the next frame it does queue.
  // (Two frames: after the long loss the 4-bit rolling counter needs one to resynchronise.)
  b.SendMeas(2000, board::Variant::kFd);
  while (fe.WaitReadable(50000000)) reads += fe.Read(&m) ? 1 : 0;
  b.SendMeas(2001, board::Variant::kFd);
  while (fe.WaitReadable(50000000)) reads += fe.Read(&m) ? 1 : 0;
  EXPECT_EQ(m.sample, 2001u);
  EXPECT_GT(fe.socket_stats().kernel_drops, 0u);
  EXPECT_EQ(fe.socket_stats().rx_frames + fe.socket_stats().kernel_drops, 2002u);
  EXPECT_GE(fe.stats().rx_dropped, fe.socket_stats().kernel_drops);
  EXPECT_GT(fe.stats().counter_gaps, 0u);
  EXPECT_GE(reads, 1u);
}

TEST(CanVcanQueues, FullTransmitQueueIsCountedNotBlocking) {
  CanSocketConfig c;
  c.ifname = kIf;
  c.sndbuf_bytes = 1;  // the kernel minimum
  CanSocket s;
  std::string err;
  ASSERT_TRUE(s.Open(c, &err)) << err;
  board::CanFrame f;
  f.id = 0x123;
  f.len = 8;
  const std::int64_t t0 = Mono();
  int ok = 0;
  for (int k = 0; k < 20000; ++k) ok += s.Send(f) ? 1 : 0;
  EXPECT_LT(Mono() - t0, 5000000000);  // never blocked
  const auto& st = s.stats();
  EXPECT_EQ(st.tx_frames, static_cast<std::uint64_t>(ok));
  EXPECT_EQ(st.tx_frames + st.tx_enobufs + st.tx_eagain + st.tx_errors, 20000u);
  EXPECT_EQ(st.tx_errors, 0u);
  std::printf("tx queue: %llu sent, %llu ENOBUFS, %llu EAGAIN\n", static_cast<unsigned long long>(st.tx_frames),
              static_cast<unsigned long long>(st.tx_enobufs), static_cast<unsigned long long>(st.tx_eagain));
}

TEST(CanVcanAlloc, ReadWriteAndWaitDoNotAllocate) {
  CanFrontEnd fe(Cfg(board::Variant::kClassic));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Board b;
  Measurement m;
  Command c;
  b.SendMeas(0, board::Variant::kClassic);
  ASSERT_TRUE(fe.WaitReadable(1000000000));
  ASSERT_TRUE(fe.Read(&m));
  fe.Write(c);
  int reads = 0;
  {
    svoc::test::MallocGuard guard;
    for (std::uint32_t s = 1; s <= 200; ++s) {
      b.SendMeas(s, board::Variant::kClassic);
      if (fe.WaitReadable(1000000000) && fe.Read(&m)) ++reads;
      c.sample = m.sample;
      fe.Write(c);
    }
    EXPECT_EQ(guard.Count(), 0u);
  }
  EXPECT_EQ(reads, 200);
}

}  // namespace
}  // namespace svoc::io
