// Serial front end over a pty pair (posix_openpt): the test plays the board on the master side with
// the same codec. Frames round-trip both ways; garbage and bit flips are detected by the CRC, counted,
// and the stream resynchronises within one frame; standard and BOTHER baud rates; no allocation on
// the Read / Write / WaitReadable paths.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <sys/resource.h>
#include <time.h>

#include <array>
#include <filesystem>
#include <memory>
#include <vector>

#include "io_drivers/board/serial_codec.hpp"
#include "io_drivers/serial/serial_frontend.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::io {
namespace {

class PtyBoard {
 public:
  PtyBoard() {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    EXPECT_GE(master_, 0);
    EXPECT_EQ(grantpt(master_), 0);
    EXPECT_EQ(unlockpt(master_), 0);
    slave_path_ = ptsname(master_);
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~PtyBoard() { close(master_); }
  const std::string& slave() const { return slave_path_; }
  void SendRaw(const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      const ssize_t w = write(master_, p, n);
      if (w > 0) {
        p += w;
        n -= static_cast<std::size_t>(w);
      } else {
        pollfd pf{master_, POLLOUT, 0};
        poll(&pf, 1, 100);
      }
    }
  }
  void SendMeas(std::uint32_t sample, double i_a = 1.0) {
    board::MeasPayload m;
    m.sample = sample;
    m.i_inv_a = {i_a, -2.0, 3.0};
    m.v_pcc_v = {70.0, -35.0, -35.0};
    m.v_grid_v = {71.0, -35.5, -35.5};
    m.v_dc_v = 200.0;
    m.status = board::status::kGatesEnabled;
    std::array<std::uint8_t, board::kSerialMaxWireBytes> w{};
    SendRaw(w.data(), enc_.EncodeMeasurement(m, w.data()));
  }
  std::size_t EncodeMeas(std::uint32_t sample, std::uint8_t* out) {
    board::MeasPayload m;
    m.sample = sample;
    return enc_.EncodeMeasurement(m, out);
  }
  // Everything the controller sent so far, decoded.
  std::vector<board::Decoded> Receive(int wait_ms = 200) {
    std::vector<board::Decoded> got;
    std::array<std::uint8_t, 1024> buf{};
    pollfd pf{master_, POLLIN, 0};
    while (poll(&pf, 1, wait_ms) > 0) {
      const ssize_t n = read(master_, buf.data(), buf.size());
      if (n <= 0) break;
      board::Decoded d;
      for (ssize_t i = 0; i < n; ++i) {
        if (dec_.Push(buf[static_cast<std::size_t>(i)], &d) == board::DecodeResult::kOk) got.push_back(d);
      }
      wait_ms = 20;
    }
    return got;
  }

 private:
  int master_ = -1;
  std::string slave_path_;
  board::SerialEncoder enc_;
  board::SerialDecoder dec_;
};

SerialFrontEndConfig Cfg(const std::string& dev, std::uint32_t baud) {
  SerialFrontEndConfig c;
  c.device = dev;
  c.baud = baud;
  return c;
}

TEST(SerialFrontEnd, StandardAndNonStandardBaudRates) {
  for (std::uint32_t baud : {115200u, 921600u, 5000000u, 6250000u}) {
    PtyBoard b;
    SerialFrontEndConfig cfg = Cfg(b.slave(), baud);
    cfg.enforce_budget = false;  // 20 kHz does not fit below ~4.9 Mbaud (next test)
    SerialFrontEnd fe(cfg);
    std::string err;
    ASSERT_TRUE(fe.Open(&err)) << err;
    EXPECT_EQ(fe.port().actual_baud(), baud);
    EXPECT_EQ(fe.port().used_bother(), baud == 5000000u || baud == 6250000u);
  }
}

TEST(SerialFrontEnd, RefusesAnExchangeRateTheBaudRateCannotCarry) {
  PtyBoard b;
  // 921600 baud: 23 B x 10 bit = 249.6 us per measurement; heartbeats 1.3 %: (0.95 - 0.013) / 249.6 us.
  SerialFrontEndConfig cfg = Cfg(b.slave(), 921600);
  SerialFrontEnd fe(cfg);
  std::string err;
  EXPECT_FALSE(fe.Open(&err));
  EXPECT_NE(err.find("highest exchange rate that fits is 3754 Hz"), std::string::npos) << err;
  cfg.sample_period_s = 1.0 / 2500;  // 20 kHz / 8
  SerialFrontEnd ok(cfg);
  EXPECT_TRUE(ok.Open(&err)) << err;
}

TEST(SerialFrontEnd, FramesRoundTripBothWays) {
  PtyBoard b;
  SerialFrontEnd fe(Cfg(b.slave(), 5000000));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Measurement m;
  EXPECT_FALSE(fe.Read(&m));
  for (std::uint32_t s = 65530; s < 65550; ++s) {  // across the 16-bit wrap
    b.SendMeas(s, 0.01 * s);
    ASSERT_TRUE(fe.WaitReadable(1000000000)) << s;
    ASSERT_TRUE(fe.Read(&m));
    EXPECT_EQ(m.sample, s);
    EXPECT_NEAR(m.i_inv_a[0], std::min(0.01 * s, 65.534), 0.001);
    EXPECT_NEAR(m.v_pcc_v[2], -35.0, 0.005);
    EXPECT_NEAR(m.t_s, s * 50e-6, 1e-9);
    EXPECT_GT(m.rx_time_ns, 0);
    Command c;
    c.sample = m.sample;
    c.v_inv_ref_v = {10.0, -20.0, 30.5};
    c.gates_enabled = true;
    EXPECT_TRUE(fe.Write(c));
  }
  EXPECT_NEAR(m.v_grid_v[0], 71.0, 0.005);  // the AUX slots have all been refreshed
  EXPECT_NEAR(m.v_dc_v, 200.0, 0.005);
  const auto got = b.Receive();
  int cmds = 0, hbs = 0;
  for (const auto& d : got) {
    if (d.kind == board::MsgKind::kCommand) {
      EXPECT_EQ(d.cmd.sample, (65530u + static_cast<unsigned>(cmds)) & 0xFFFF);
      EXPECT_NEAR(d.cmd.ref[2], 30.5, 1e-9);
      EXPECT_TRUE(d.cmd.gate_enable);
      ++cmds;
    }
    if (d.kind == board::MsgKind::kCtrlHeartbeat) ++hbs;
  }
  EXPECT_EQ(cmds, 20);
  EXPECT_GE(hbs, 1);
  EXPECT_EQ(fe.stats().rx, 20u);
  EXPECT_EQ(fe.stats().tx, 20u);
  EXPECT_EQ(fe.stats().counter_gaps, 0u);
  EXPECT_EQ(fe.stats().decode_errors, 0u);
}

TEST(SerialFrontEnd, GarbageAndBitFlipsAreCountedAndTheStreamResynchronises) {
  PtyBoard b;
  SerialFrontEnd fe(Cfg(b.slave(), 5000000));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Measurement m;
  std::array<std::uint8_t, board::kSerialMaxWireBytes> w{};
  std::uint32_t s = 0;
  std::uint64_t damaged = 0;
  for (int round = 0; round < 50; ++round) {
    // One good frame, then a damaged one (bit flip or garbage), then a good one that must decode.
    b.SendMeas(s++);
    ASSERT_TRUE(fe.WaitReadable(1000000000));
    ASSERT_TRUE(fe.Read(&m));
    EXPECT_EQ(m.sample, s - 1);
    const std::size_t n = b.EncodeMeas(s++, w.data());
    if (round % 2 == 0) {
      w[1 + static_cast<std::size_t>(round) % (n - 2)] ^= static_cast<std::uint8_t>(1u << (round % 8));
      b.SendRaw(w.data(), n);
    } else {
      const std::uint8_t junk[] = {0xDE, 0xAD, 0xBE, 0xEF, 0x01};
      b.SendRaw(junk, sizeof junk);  // no delimiter: merges with the next frame
      b.SendRaw(w.data(), n);
    }
    ++damaged;
    b.SendMeas(s++);
    ASSERT_TRUE(fe.WaitReadable(1000000000));
    ASSERT_TRUE(fe.Read(&m));
    EXPECT_EQ(m.sample, s - 1) << "not resynchronised within one frame, round " << round;
  }
  const auto& st = fe.link_stats().rx;
  // Each damaged frame is rejected once, or twice when the flip created a 0x00 (a delimiter) and
  // split it in two pieces; never accepted.
  EXPECT_GE(st.crc_errors + st.framing_errors, damaged);
  EXPECT_LE(st.crc_errors + st.framing_errors, 2 * damaged);
  EXPECT_EQ(st.resyncs, st.crc_errors + st.framing_errors);
  EXPECT_EQ(st.lost_frames, damaged);       // each damaged frame leaves a rolling-counter gap
  EXPECT_EQ(fe.stats().decode_errors, st.resyncs);
  EXPECT_EQ(fe.stats().counter_gaps, damaged);  // and a sample-counter gap
  EXPECT_GT(st.crc_errors, 0u);
}

TEST(SerialFrontEnd, ReadWriteAndWaitDoNotAllocate) {
  PtyBoard b;
  SerialFrontEnd fe(Cfg(b.slave(), 5000000));
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  Measurement m;
  Command c;
  b.SendMeas(0);  // warm up
  ASSERT_TRUE(fe.WaitReadable(1000000000));
  ASSERT_TRUE(fe.Read(&m));
  fe.Write(c);
  int reads = 0;
  {
    svoc::test::MallocGuard guard;
    for (std::uint32_t s = 1; s <= 200; ++s) {
      b.SendMeas(s);  // the encoder is allocation-free too
      if (fe.WaitReadable(1000000000) && fe.Read(&m)) ++reads;
      c.sample = m.sample;
      fe.Write(c);
    }
    EXPECT_EQ(guard.Count(), 0u);
  }
  EXPECT_EQ(reads, 200);
  b.Receive(50);
}


double ThreadCpuS() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

// Regression: a hung-up tty (cable pulled: the pty master closed) reads 0 bytes like an
// idle one and polls ready at once, so WaitReadable used to spin at 100 % CPU until its timeout and
// the front end never noticed. Now: the hang-up is detected (POLLHUP / EIO) and counted, the wait
// sleeps, and a helper thread reopens the device path when it reappears.
TEST(SerialFrontEnd, HangUpIsDetectedWithoutSpinningAndTheDeviceIsReopened) {
  const std::string link = std::filesystem::temp_directory_path().string() + "/svoc_serial_hup_" + std::to_string(getpid());
  std::filesystem::remove(link);
  auto b1 = std::make_unique<PtyBoard>();
  std::filesystem::create_symlink(b1->slave(), link);
  SerialFrontEndConfig cfg;
  cfg.device = link;
  cfg.enforce_budget = false;
  cfg.reopen_period_s = 0.01;
  SerialFrontEnd fe(cfg);
  std::string err;
  ASSERT_TRUE(fe.Open(&err)) << err;
  b1->SendMeas(1);
  Measurement m;
  ASSERT_TRUE(fe.WaitReadable(1000000000));
  ASSERT_TRUE(fe.Read(&m));
  b1.reset();  // cable pulled
  const double c0 = ThreadCpuS();
  EXPECT_FALSE(fe.WaitReadable(200000000));
  const double cpu = ThreadCpuS() - c0;
  EXPECT_LT(cpu, 0.05) << "spinning on the hung-up tty";
  EXPECT_EQ(fe.link_stats().hangups, 1u);
  EXPECT_TRUE(fe.link_stats().down);
  Command c;
  EXPECT_FALSE(fe.Write(c));  // nothing goes to a pulled cable: dropped and counted
  EXPECT_GE(fe.stats().tx_dropped, 1u);
  // Plugged in again (a new pty at the same path).
  PtyBoard b2;
  std::filesystem::remove(link);
  std::filesystem::create_symlink(b2.slave(), link);
  bool got = false;
  for (int k = 0; k < 100 && !got; ++k) {
    b2.SendMeas(static_cast<std::uint32_t>(2 + k));
    got = fe.WaitReadable(20000000) && fe.Read(&m);
  }
  EXPECT_TRUE(got);
  EXPECT_EQ(fe.link_stats().reopens, 1u);
  EXPECT_FALSE(fe.link_stats().down);
  EXPECT_TRUE(fe.Write(c));
  fe.Close();
  std::filesystem::remove(link);
}

}  // namespace
}  // namespace svoc::io
