// The allocation-free send path (io_drivers/lcm/udpm_sender.hpp) writes what LCM writes: LCM's own
// receiver (lcm::LCM::handle) decodes its messages, sequence numbers follow one another, and a
// message LCM would have to fragment is refused, not sent. Real udpm in a private namespace
// (scripts/netns.sh).
#include <gtest/gtest.h>

#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>

#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"

namespace svoc::test {
namespace {

constexpr const char* kUrl = "udpm://239.255.76.67:7671?ttl=0";

io::LcmUrl Url() {
  io::LcmUrl u;
  std::string why;
  EXPECT_TRUE(io::ParseLcmUrl(kUrl, &u, &why)) << why;
  return u;
}

struct Sink {
  std::vector<svoc_lcm::command_t> got;
  void On(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::command_t* c) { got.push_back(*c); }
};

TEST(UdpmSender, LcmsOwnReceiverDecodesEveryMessageItSends) {
  lcm::LCM bus(kUrl);
  ASSERT_TRUE(bus.good());
  Sink sink;
  bus.subscribe("SVOC_TEST_CMD", &Sink::On, &sink);
  io::UdpmSender tx(Url());
  std::string err;
  ASSERT_TRUE(tx.Open(&err)) << err;
  for (int k = 0; k < 5; ++k) {
    svoc_lcm::command_t c{};
    c.seq = k;
    c.sample = 1000 + k;
    c.t_s = 0.05 * k;
    c.v_inv_ref_v[1] = -163.5 + k;
    c.modulation[2] = 0.25;
    c.gates_enabled = k % 2 == 0;
    ASSERT_TRUE(tx.Publish("SVOC_TEST_CMD", c));
    ASSERT_GT(bus.handleTimeout(2000), 0) << "LCM received nothing for message " << k;
  }
  ASSERT_EQ(sink.got.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(sink.got[k].sample, 1000 + k);
    EXPECT_EQ(sink.got[k].v_inv_ref_v[1], -163.5 + k);
    EXPECT_EQ(sink.got[k].modulation[2], 0.25);
    EXPECT_EQ(sink.got[k].gates_enabled, k % 2 == 0);
  }
  EXPECT_EQ(tx.sent(), 5u);
  EXPECT_EQ(tx.errors(), 0u);
}

TEST(UdpmSender, AMessageLcmWouldFragmentOrABadChannelNameIsRefusedAndNotSent) {
  io::UdpmReceiver rx(Url());
  std::string err;
  ASSERT_TRUE(rx.Open(&err)) << err;
  int received = 0;
  rx.Subscribe("SVOC_BIG", [&](const std::uint8_t*, std::size_t, std::string_view) { ++received; });
  io::UdpmSender tx(Url());
  ASSERT_TRUE(tx.Open(&err)) << err;
  // LCM sends channel + NUL + payload <= 1400 bytes in one datagram: "SVOC_BIG" + NUL = 9.
  const std::vector<std::uint8_t> fits(1400 - 9, 0x5a), too_big(1400 - 8, 0x5a);
  EXPECT_TRUE(tx.Send("SVOC_BIG", fits.data(), fits.size()));
  EXPECT_FALSE(tx.Send("SVOC_BIG", too_big.data(), too_big.size()));
  EXPECT_FALSE(tx.Send("", fits.data(), 1));
  EXPECT_FALSE(tx.Send(std::string(64, 'C').c_str(), fits.data(), 1));  // LCM's channel names are <= 63
  EXPECT_EQ(tx.sent(), 1u);
  while (rx.Wait(200) > 0) {
  }
  EXPECT_EQ(received, 1);
  EXPECT_EQ(rx.stats().fragments_dropped + rx.stats().malformed, 0u);
}

TEST(UdpmSender, ANeverOpenedSenderSendsNothingAndSaysSo) {
  io::UdpmSender tx(Url());
  const std::uint8_t b[4] = {1, 2, 3, 4};
  EXPECT_FALSE(tx.Send("SVOC_X", b, sizeof b));
  EXPECT_EQ(tx.sent(), 0u);
}

// The kernel filter of a tool that shares the control bus: SVOC_MEAS and SVOC_CMD never reach its
// socket; everything else does, including names that share a prefix with them and messages too
// short for the comparison.
TEST(UdpmReceiverKernelFilter, DropsExactlyTheNamedChannelsBeforeTheyReachTheSocket) {
  io::UdpmReceiver rx(Url());
  std::string err;
  ASSERT_TRUE(rx.Open(&err)) << err;
  ASSERT_TRUE(rx.DropInKernel({"SVOC_MEAS", "SVOC_CMD"}, &err)) << err;
  std::vector<std::string> got;
  for (const char* c : {"SVOC_MEAS", "SVOC_CMD", "SVOC_CMDX", "SVOC_CM", "SVOC_MEAS_OLD", "SVOC_GRID_EVENT_ACK", "X"}) {
    rx.Subscribe(c, [&got](const std::uint8_t*, std::size_t, std::string_view ch) { got.emplace_back(ch); });
  }
  io::UdpmSender tx(Url());
  ASSERT_TRUE(tx.Open(&err)) << err;
  const std::uint8_t payload[32] = {};
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(tx.Send("SVOC_MEAS", payload, sizeof payload));
    ASSERT_TRUE(tx.Send("SVOC_CMD", payload, sizeof payload));
  }
  for (const char* c : {"SVOC_CMDX", "SVOC_CM", "SVOC_MEAS_OLD", "SVOC_GRID_EVENT_ACK"}) ASSERT_TRUE(tx.Send(c, payload, 4));
  ASSERT_TRUE(tx.Send("X", payload, 0));  // 10 bytes: shorter than any name compared
  while (rx.Wait(200) > 0) {
  }
  EXPECT_EQ(got, (std::vector<std::string>{"SVOC_CMDX", "SVOC_CM", "SVOC_MEAS_OLD", "SVOC_GRID_EVENT_ACK", "X"}));
  EXPECT_EQ(rx.stats().messages, 5u) << "the 200 dropped messages must not reach user space";
}

TEST(UdpmReceiverKernelFilter, ChannelNamesLcmCannotCarryAreRefused) {
  EXPECT_TRUE(io::UdpmReceiver::DropFilter({""}).empty());
  EXPECT_TRUE(io::UdpmReceiver::DropFilter({std::string(64, 'C')}).empty());
  EXPECT_FALSE(io::UdpmReceiver::DropFilter({std::string(63, 'C')}).empty());
  io::UdpmReceiver never_opened(Url());
  std::string err;
  EXPECT_FALSE(never_opened.DropInKernel({"SVOC_MEAS"}, &err));
  EXPECT_NE(err.find("after Open()"), std::string::npos) << err;
}

}  // namespace
}  // namespace svoc::test
