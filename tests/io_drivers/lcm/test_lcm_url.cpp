// The one LCM URL parser (io_drivers/lcm/lcm_url.hpp) and the [hil] bus checks built on it
// (security::CheckHilBusUrls), and the datagram parse of the bounded receive path
// (io_drivers/lcm/udpm_receiver.hpp). No sockets.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/security/auth_config.hpp"

namespace svoc::io {
namespace {

std::string Why(const std::string& url) {
  LcmUrl u;
  std::string why;
  EXPECT_FALSE(ParseLcmUrl(url, &u, &why)) << url << " accepted as " << u.text;
  return why;
}

TEST(LcmUrl, TheCanonicalFormsParseAndAreRebuiltExactly) {
  LcmUrl u;
  ASSERT_TRUE(ParseLcmUrl("udpm://239.255.76.67:7667?ttl=0", &u, nullptr));
  EXPECT_EQ(u.group, 0xEFFF4C43u);
  EXPECT_EQ(u.port, 7667);
  EXPECT_EQ(u.ttl, 0);
  EXPECT_EQ(u.text, "udpm://239.255.76.67:7667?ttl=0");
  ASSERT_TRUE(ParseLcmUrl("udpm://239.255.76.67:7668", &u, nullptr));
  EXPECT_EQ(u.text, "udpm://239.255.76.67:7668?ttl=0") << "no ttl: 0, written out";
  ASSERT_TRUE(ParseLcmUrl("udpm://224.0.0.1:1?recv_buf_size=16777216&ttl=255", &u, nullptr));
  EXPECT_EQ(u.ttl, 255);
  EXPECT_EQ(u.recv_buf_size, 16777216);
  EXPECT_EQ(u.text, "udpm://224.0.0.1:1?ttl=255&recv_buf_size=16777216");
  ASSERT_TRUE(ParseLcmUrl("memq://", &u, nullptr));
  EXPECT_FALSE(u.network());
}

// LCM keeps the LAST of a repeated option: `?ttl=0&ttl=1` sends with TTL 1 while a check that reads
// the first one sees 0. A repeated option is refused.
TEST(LcmUrl, ARepeatedUnknownOrMalformedOptionIsRefusedWithTheReason) {
  EXPECT_NE(Why("udpm://239.255.76.67:7667?ttl=0&ttl=1").find("ttl is given twice"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:7667?recv_buf_size=4096&recv_buf_size=8192").find("twice"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:7667?ttl=0?ttl=1").find("second '?'"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:7667?tll=1").find("unknown option \"tll\""), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:7667?transmit_only=1").find("unknown option"), std::string::npos);
  for (const char* bad : {"ttl=01", "ttl=1x", "ttl=-1", "ttl=+1", "ttl= 1", "ttl=0x10", "ttl=256", "ttl="}) {
    EXPECT_FALSE(Why(std::string("udpm://239.255.76.67:7667?") + bad).empty()) << bad;
  }
  EXPECT_NE(Why("udpm://239.255.76.67:7667?ttl").find("NAME=VALUE"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:7667?ttl=0&").find("NAME=VALUE"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:7667?recv_buf_size=100").find("4096"), std::string::npos);
}

TEST(LcmUrl, AMalformedAddressPortOrProviderIsRefusedWithTheReason) {
  EXPECT_NE(Why("").find("LCM_DEFAULT_URL"), std::string::npos) << "an empty URL would be LCM's environment default";
  EXPECT_NE(Why("udpm://").find("no port"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67").find("port 0"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:0").find("1..65535"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:65536").find("1..65535"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67:76x7").find("port"), std::string::npos);
  EXPECT_NE(Why("udpm://192.168.1.50:7667").find("not a multicast"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.076.67:7667").find("dotted-decimal"), std::string::npos) << "octal in inet_aton";
  EXPECT_NE(Why("udpm://4026543171:7667").find("dotted-decimal"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76:7667").find("4 parts"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.67.1:7667").find("4 parts"), std::string::npos);
  EXPECT_NE(Why("udpm://239.255.76.256:7667").find("dotted-decimal"), std::string::npos);
  EXPECT_NE(Why("tcpq://127.0.0.1:7700").find("udpm://"), std::string::npos);
  EXPECT_NE(Why("file:///tmp/x.lcmlog").find("udpm://"), std::string::npos);
  EXPECT_FALSE(Why("memq://?x=1").empty());
  EXPECT_FALSE(Why(" udpm://239.255.76.67:7667").empty());
}

TEST(LcmUrl, TwoUrlsAreTheSameBusWhenGroupAndPortAgree) {
  LcmUrl a, b, c, m1, m2;
  ASSERT_TRUE(ParseLcmUrl("udpm://239.255.76.67:7667?ttl=0", &a, nullptr));
  ASSERT_TRUE(ParseLcmUrl("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=65536", &b, nullptr));
  ASSERT_TRUE(ParseLcmUrl("udpm://239.255.76.67:7668?ttl=0", &c, nullptr));
  ASSERT_TRUE(ParseLcmUrl("memq://", &m1, nullptr));
  ASSERT_TRUE(ParseLcmUrl("memq://", &m2, nullptr));
  EXPECT_TRUE(a.SameBus(b)) << "the strings differ, the sockets do not";
  EXPECT_FALSE(a.SameBus(c));
  EXPECT_TRUE(m1.SameBus(m2));
  EXPECT_FALSE(a.SameBus(m1));
}

// The [hil] table: every process reads it through security::CheckHilBusUrls.
std::string HilError(const std::string& control, const std::string& ops, bool allow_lan = false) {
  const std::string text = "[hil]\ncontrol_url = \"" + control + "\"\nops_url = \"" + ops + "\"\n";
  const toml::table t = config::ParseString(text, "hil.toml");
  config::TableReader r(t, "hil.toml");
  config::TableReader h = r.Table("hil");
  try {
    const security::BusUrls b = security::CheckHilBusUrls(h, "control_url", "ops_url", allow_lan);
    EXPECT_EQ(b.control.text.rfind("udpm://", 0), 0u);
    return "";
  } catch (const config::ConfigError& e) {
    return e.what();
  }
}

TEST(LcmUrl, TheHilTableIsCheckedByTheOneParser) {
  EXPECT_EQ(HilError("udpm://239.255.76.67:7667?ttl=0", "udpm://239.255.76.67:7668?ttl=0"), "");
  const std::string twice = HilError("udpm://239.255.76.67:7667?ttl=0&ttl=1", "udpm://239.255.76.67:7668?ttl=0");
  EXPECT_NE(twice.find("control_url"), std::string::npos) << twice;
  EXPECT_NE(twice.find("ttl is given twice"), std::string::npos) << twice;
  const std::string lan = HilError("udpm://239.255.76.67:7667?ttl=1", "udpm://239.255.76.67:7668?ttl=0");
  EXPECT_NE(lan.find("allow_lan = true"), std::string::npos) << lan;
  EXPECT_EQ(HilError("udpm://239.255.76.67:7667?ttl=1", "udpm://239.255.76.67:7668?ttl=0", true), "");
  const std::string same = HilError("udpm://239.255.76.67:7667?ttl=0", "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=65536");
  EXPECT_NE(same.find("ops_url"), std::string::npos) << same;
  EXPECT_NE(same.find("same bus"), std::string::npos) << same;
  const std::string bad = HilError("udpm://239.255.76.67:7667?ttl=0", "udpm://239.255.76.67");
  EXPECT_NE(bad.find("hil.toml"), std::string::npos) << bad;
  EXPECT_NE(bad.find("no port"), std::string::npos) << bad;
}

std::vector<std::uint8_t> Packet(std::uint32_t magic, const std::string& channel, std::size_t payload) {
  std::vector<std::uint8_t> p(8 + channel.size() + 1 + payload, 0xab);
  for (int i = 0; i < 4; ++i) p[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(magic >> (24 - 8 * i));
  p[4] = p[5] = p[6] = 0;
  p[7] = 7;  // sequence number
  std::memcpy(p.data() + 8, channel.data(), channel.size());
  p[8 + channel.size()] = 0;
  return p;
}

TEST(UdpmReceiver, OnlyWholeSingleDatagramMessagesAreDeliveredFragmentsAreNot) {
  std::string_view channel;
  const std::uint8_t* payload = nullptr;
  std::size_t n = 0;
  auto parse = [&](const std::vector<std::uint8_t>& p) { return UdpmReceiver::Parse(p.data(), p.size(), &channel, &payload, &n); };
  const auto msg = Packet(0x4c433032, "SVOC_MEAS", 100);
  ASSERT_EQ(parse(msg), UdpmReceiver::Packet::kMessage);
  EXPECT_EQ(channel, "SVOC_MEAS");
  EXPECT_EQ(n, 100u);
  EXPECT_EQ(payload, msg.data() + 8 + 10);
  EXPECT_EQ(parse(Packet(0x4c433032, "SVOC_MEAS", 0)), UdpmReceiver::Packet::kMessage);
  EXPECT_EQ(n, 0u);
  EXPECT_EQ(parse(Packet(0x4c433033, "SVOC_MEAS", 64)), UdpmReceiver::Packet::kFragment);
  EXPECT_EQ(parse(Packet(0x4c433034, "SVOC_MEAS", 64)), UdpmReceiver::Packet::kMalformed);
  EXPECT_EQ(parse(Packet(0x4c433032, "", 10)), UdpmReceiver::Packet::kMalformed) << "no channel name";
  EXPECT_EQ(parse(Packet(0x4c433032, std::string(64, 'C'), 10)), UdpmReceiver::Packet::kMalformed) << "> 63 characters";
  EXPECT_EQ(parse(Packet(0x4c433032, std::string(63, 'C'), 10)), UdpmReceiver::Packet::kMessage);
  auto unterminated = Packet(0x4c433032, "SVOC_MEAS", 0);
  unterminated.pop_back();  // the NUL
  EXPECT_EQ(parse(unterminated), UdpmReceiver::Packet::kMalformed);
  EXPECT_EQ(UdpmReceiver::Parse(msg.data(), 3, &channel, &payload, &n), UdpmReceiver::Packet::kMalformed);
  EXPECT_EQ(UdpmReceiver::Parse(msg.data(), 8, &channel, &payload, &n), UdpmReceiver::Packet::kMalformed);
}

}  // namespace
}  // namespace svoc::io
