// The LCM codec without sockets: front-end structs <-> LCM messages, and every double survives
// encode/decode bit for bit (LCM 1.3.1's strict-aliasing bug made decoded doubles read 0.0).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/setpoint_t.hpp>

#include "io_drivers/lcm/lcm_codec.hpp"

namespace svoc::io {
namespace {

template <typename T>
T RoundTrip(const T& in) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(in.getEncodedSize()));
  EXPECT_EQ(in.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  T out{};
  EXPECT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return out;
}

TEST(LcmCodec, MeasurementSurvivesEncodeDecodeBitForBit) {
  Measurement m;
  m.sample = 123456;
  m.t_s = 123456 * 50e-6;
  m.i_inv_a = {1.0 / 3.0, -2.5e-17, 14.142135623730951};
  m.v_pcc_v = {70.71067811865476, -35.35, std::nan("")};
  m.v_grid_v = {0.1, 0.2, -0.3};
  m.v_dc_v = 200.0;
  svoc_lcm::measurement_t msg{};
  ToLcm(m, 7, &msg);
  const svoc_lcm::measurement_t back = RoundTrip(msg);
  Measurement m2;
  ASSERT_TRUE(FromLcm(back, &m2));
  EXPECT_EQ(back.seq, 7);
  EXPECT_EQ(m2.sample, m.sample);
  EXPECT_EQ(std::memcmp(&m2.t_s, &m.t_s, 8), 0);
  for (int x = 0; x < 3; ++x) {
    EXPECT_EQ(std::memcmp(&m2.i_inv_a[x], &m.i_inv_a[x], 8), 0);
    EXPECT_EQ(std::memcmp(&m2.v_pcc_v[x], &m.v_pcc_v[x], 8), 0);
    EXPECT_EQ(std::memcmp(&m2.v_grid_v[x], &m.v_grid_v[x], 8), 0);
  }
  EXPECT_EQ(m2.v_dc_v, 200.0);
}

TEST(LcmCodec, CommandSurvivesEncodeDecode) {
  Command c;
  c.sample = 42;
  c.v_inv_ref_v = {99.9, -0.001, 1e-300};
  c.modulation = {0.999, -1e-5, 0.0};
  c.gates_enabled = true;
  svoc_lcm::command_t msg{};
  ToLcm(c, 0.0021, 3, &msg);
  Command c2;
  ASSERT_TRUE(FromLcm(RoundTrip(msg), &c2));
  EXPECT_EQ(c2.sample, 42u);
  EXPECT_EQ(c2.v_inv_ref_v, c.v_inv_ref_v);
  EXPECT_EQ(c2.modulation, c.modulation);
  EXPECT_TRUE(c2.gates_enabled);
}

TEST(LcmCodec, ANegativeSampleCounterIsRejected) {
  svoc_lcm::measurement_t msg{};
  msg.sample = -1;
  Measurement m;
  EXPECT_FALSE(FromLcm(msg, &m));
}

TEST(LcmCodec, NanSetpointAndGridEventFieldsSurviveSoValidationSeesThem) {
  svoc_lcm::setpoint_t sp{};
  sp.p_w[1] = std::nan("");
  sp.q_var[2] = 123.25;
  const auto sp2 = RoundTrip(sp);
  EXPECT_TRUE(std::isnan(sp2.p_w[1]));
  EXPECT_EQ(sp2.q_var[2], 123.25);
  svoc_lcm::grid_event_t ge{};
  ge.phases[1] = 1;
  ge.has_residual = 1;
  ge.residual_pu = 0.5;
  ge.ramp_s = 2.0;
  const auto ge2 = RoundTrip(ge);
  EXPECT_EQ(ge2.residual_pu, 0.5);
  EXPECT_EQ(ge2.ramp_s, 2.0);
  EXPECT_EQ(ge2.phases[1], 1);
}

}  // namespace
}  // namespace svoc::io
