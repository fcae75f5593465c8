// Serial codec: CRC-16/CCITT-FALSE, COBS, frame round trips, garbage / bit flips detected, counted
// and resynchronised within one frame; zero allocations on the encode / decode paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

#include "io_drivers/board/serial_codec.hpp"
#include "tests/support/malloc_guard.hpp"

namespace svoc::board {
namespace {

TEST(SerialCodec, Crc16CcittFalseCheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(Crc16CcittFalse(reinterpret_cast<const std::uint8_t*>(s), 9), 0x29B1);
  EXPECT_EQ(Crc16CcittFalse(nullptr, 0), 0xFFFF);
}

TEST(SerialCodec, CobsKnownVectorsAndRoundTrip) {
  struct V {
    std::vector<std::uint8_t> in, out;
  };
  const std::vector<V> vectors{
      {{0x00}, {0x01, 0x01}},
      {{0x00, 0x00}, {0x01, 0x01, 0x01}},
      {{0x11, 0x22, 0x00, 0x33}, {0x03, 0x11, 0x22, 0x02, 0x33}},
      {{0x11, 0x22, 0x33, 0x44}, {0x05, 0x11, 0x22, 0x33, 0x44}},
      {{0x11, 0x00, 0x00, 0x00}, {0x02, 0x11, 0x01, 0x01, 0x01}},
  };
  for (const V& v : vectors) {
    std::array<std::uint8_t, 300> enc{}, dec{};
    const std::size_t n = CobsEncode(v.in.data(), v.in.size(), enc.data());
    ASSERT_EQ(std::vector<std::uint8_t>(enc.begin(), enc.begin() + static_cast<long>(n)), v.out);
    std::size_t m = 0;
    ASSERT_TRUE(CobsDecode(enc.data(), n, dec.data(), dec.size(), &m));
    EXPECT_EQ(std::vector<std::uint8_t>(dec.begin(), dec.begin() + static_cast<long>(m)), v.in);
  }
  // 254 non-zero bytes: one 0xFF block.
  std::vector<std::uint8_t> big(254, 0x5A);
  std::array<std::uint8_t, 300> enc{}, dec{};
  const std::size_t n = CobsEncode(big.data(), big.size(), enc.data());
  EXPECT_EQ(enc[0], 0xFF);
  std::size_t m = 0;
  ASSERT_TRUE(CobsDecode(enc.data(), n, dec.data(), dec.size(), &m));
  EXPECT_EQ(m, 254u);
  // Malformed: a code byte pointing past the end.
  const std::uint8_t bad[] = {0x05, 0x11, 0x22};
  EXPECT_FALSE(CobsDecode(bad, 3, dec.data(), dec.size(), &m));
}

MeasPayload Meas(std::uint32_t s) {
  MeasPayload m;
  m.sample = s;
  m.i_inv_a = {1.234, -14.142, 0.0};
  m.v_pcc_v = {70.71, -35.35, -35.36};
  m.v_grid_v = {10.0, 20.0, -30.0};
  m.v_dc_v = 200.0;
  m.status = status::kGatesEnabled | status::kRefSaturated;
  return m;
}

int Feed(SerialDecoder* dec, const std::uint8_t* p, std::size_t n, std::vector<Decoded>* got) {
  int rejected = 0;
  Decoded d;
  for (std::size_t i = 0; i < n; ++i) {
    const DecodeResult r = dec->Push(p[i], &d);
    if (r == DecodeResult::kOk) got->push_back(d);
    if (r != DecodeResult::kOk && r != DecodeResult::kPartial) ++rejected;
  }
  return rejected;
}

TEST(SerialCodec, EveryFrameRoundTripsWithTheDocumentedWireSizes) {
  SerialEncoder enc;
  SerialDecoder dec;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  std::vector<Decoded> got;
  // Four measurements fill the AUX slots (v_grid a, b, c, v_dc).
  for (std::uint32_t s = 100; s < 104; ++s) {
    const std::size_t n = enc.EncodeMeasurement(Meas(s), w.data());
    EXPECT_EQ(n, kSerialMeasWireBytes);
    EXPECT_EQ(std::count(w.begin(), w.begin() + static_cast<long>(n), 0), 1);  // only the delimiter
    Feed(&dec, w.data(), n, &got);
  }
  ASSERT_EQ(got.size(), 4u);
  const MeasPayload& m = got.back().meas;
  EXPECT_EQ(m.sample, 103u);
  EXPECT_EQ(m.sample_bits, 16);
  EXPECT_NEAR(m.i_inv_a[1], -14.142, 0.001);
  EXPECT_NEAR(m.v_pcc_v[0], 70.71, 0.005);
  EXPECT_NEAR(m.v_grid_v[0], 10.0, 0.005);
  EXPECT_NEAR(m.v_grid_v[1], 20.0, 0.005);
  EXPECT_NEAR(m.v_grid_v[2], -30.0, 0.005);
  EXPECT_NEAR(m.v_dc_v, 200.0, 0.005);
  EXPECT_EQ(m.status, Meas(0).status);

  CommandPayload c;
  c.sample = 0x12345;
  c.mode = RefMode::kModulation;
  c.ref = {0.5, -0.25, 1.0};
  c.gate_enable = true;
  std::size_t n = enc.EncodeCommand(c, w.data());
  EXPECT_EQ(n, kSerialCmdWireBytes);
  Feed(&dec, w.data(), n, &got);
  ASSERT_EQ(got.back().kind, MsgKind::kCommand);
  EXPECT_EQ(got.back().cmd.sample, 0x2345u);
  EXPECT_EQ(got.back().cmd.mode, RefMode::kModulation);
  EXPECT_TRUE(got.back().cmd.gate_enable);
  EXPECT_NEAR(got.back().cmd.ref[1], -0.25, 1e-9);
  c.mode = RefMode::kVoltage;
  c.ref = {99.0, -99.0, 0.01};
  Feed(&dec, w.data(), enc.EncodeCommand(c, w.data()), &got);
  EXPECT_EQ(got.back().cmd.mode, RefMode::kVoltage);
  EXPECT_NEAR(got.back().cmd.ref[0], 99.0, 1e-9);

  n = enc.EncodeHeartbeat(HeartbeatPayload{NodeState::kStandby, 1, 4242, 3}, false, w.data());
  EXPECT_EQ(n, kSerialHeartbeatWireBytes);
  Feed(&dec, w.data(), n, &got);
  EXPECT_EQ(got.back().kind, MsgKind::kCtrlHeartbeat);
  EXPECT_EQ(got.back().hb.uptime_ms, 4242u);
  Feed(&dec, w.data(), enc.EncodeHeartbeat(HeartbeatPayload{}, true, w.data()), &got);
  EXPECT_EQ(got.back().kind, MsgKind::kBoardHeartbeat);
  Feed(&dec, w.data(), enc.EncodeFault(FaultPayload{FaultCode::kOvercurrent, status::kTripOcA, 77}, w.data()), &got);
  EXPECT_EQ(got.back().kind, MsgKind::kFault);
  EXPECT_EQ(got.back().fault.code, FaultCode::kOvercurrent);
  EXPECT_EQ(got.back().fault.sample, 77u);
  EXPECT_EQ(dec.stats().rejected(), 0u);
  EXPECT_EQ(dec.stats().ok, 9u);
}

// A stream of measurements with damage injected; returns the samples decoded.
std::vector<std::uint32_t> SamplesOf(const std::vector<Decoded>& got) {
  std::vector<std::uint32_t> s;
  for (const Decoded& d : got) s.push_back(d.meas.sample);
  return s;
}

TEST(SerialCodec, GarbageIsCountedAndTheStreamResynchronisesWithinOneFrame) {
  SerialEncoder enc;
  SerialDecoder dec;
  std::vector<std::uint8_t> stream;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  auto put = [&](std::uint32_t s) {
    const std::size_t n = enc.EncodeMeasurement(Meas(s), w.data());
    stream.insert(stream.end(), w.begin(), w.begin() + static_cast<long>(n));
  };
  put(0);
  put(1);
  // Garbage without a delimiter in front of frame 2: frame 2 is lost, frame 3 is fine.
  const std::uint8_t junk[] = {0x13, 0x37, 0xC0, 0xFF, 0xEE};
  stream.insert(stream.end(), std::begin(junk), std::end(junk));
  put(2);
  put(3);
  // Garbage with delimiters and a long run (overflow) between frames: no valid frame lost.
  const std::uint8_t junk2[] = {0x00, 0x42, 0x00, 0x99, 0x98};
  stream.insert(stream.end(), std::begin(junk2), std::end(junk2));
  stream.push_back(0x00);
  stream.insert(stream.end(), 100, 0x77);
  stream.push_back(0x00);
  put(4);
  std::vector<Decoded> got;
  Feed(&dec, stream.data(), stream.size(), &got);
  EXPECT_EQ(SamplesOf(got), (std::vector<std::uint32_t>{0, 1, 3, 4}));
  EXPECT_GE(dec.stats().resyncs, 4u);  // frame 2 + junk, 0x42, 0x99 0x98, the long run
  EXPECT_EQ(dec.stats().framing_errors + dec.stats().crc_errors, dec.stats().resyncs);
  EXPECT_EQ(dec.stats().lost_frames, 1u);  // frame 2, seen as a counter gap
}

TEST(SerialCodec, EverySingleBitFlipIsDetectedByTheCrc) {
  SerialEncoder enc;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{}, nxt{};
  const std::size_t n = enc.EncodeMeasurement(Meas(5), w.data());
  const std::size_t n2 = enc.EncodeMeasurement(Meas(6), nxt.data());
  int flips = 0;
  for (std::size_t byte = 0; byte + 1 < n; ++byte) {  // not the delimiter
    for (int bit = 0; bit < 8; ++bit) {
      SerialDecoder dec;
      std::vector<std::uint8_t> s(w.begin(), w.begin() + static_cast<long>(n));
      s[byte] ^= static_cast<std::uint8_t>(1u << bit);
      s.insert(s.end(), nxt.begin(), nxt.begin() + static_cast<long>(n2));
      std::vector<Decoded> got;
      Feed(&dec, s.data(), s.size(), &got);
      // The damaged frame never decodes; the next one always does (resync within one frame).
      ASSERT_FALSE(got.empty()) << byte << ":" << bit;
      EXPECT_EQ(got.back().meas.sample, 6u) << byte << ":" << bit;
      EXPECT_EQ(got.size(), 1u) << byte << ":" << bit;
      EXPECT_GE(dec.stats().crc_errors + dec.stats().framing_errors, 1u);
      ++flips;
    }
  }
  EXPECT_EQ(flips, 8 * 22);
}

TEST(SerialCodec, RepeatedFrameAndWrongLengthRejected) {
  SerialEncoder enc;
  SerialDecoder dec;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  const std::size_t n = enc.EncodeCommand(CommandPayload{}, w.data());
  std::vector<Decoded> got;
  Feed(&dec, w.data(), n, &got);
  Feed(&dec, w.data(), n, &got);  // repeated
  EXPECT_EQ(got.size(), 1u);
  EXPECT_EQ(dec.stats().repeated, 1u);
  // A valid CRC over a wrong-length command payload / an unknown type.
  std::array<std::uint8_t, 8> raw{0x30 | 0x05, 1, 2, 3};
  std::uint16_t crc = Crc16CcittFalse(raw.data(), 4);
  raw[4] = static_cast<std::uint8_t>(crc >> 8);
  raw[5] = static_cast<std::uint8_t>(crc);
  std::array<std::uint8_t, 16> e{};
  std::size_t m = CobsEncode(raw.data(), 6, e.data());
  e[m++] = 0;
  Feed(&dec, e.data(), m, &got);
  EXPECT_EQ(dec.stats().bad_length, 1u);
  raw[0] = 0xE0;
  crc = Crc16CcittFalse(raw.data(), 4);
  raw[4] = static_cast<std::uint8_t>(crc >> 8);
  raw[5] = static_cast<std::uint8_t>(crc);
  m = CobsEncode(raw.data(), 6, e.data());
  e[m++] = 0;
  Feed(&dec, e.data(), m, &got);
  EXPECT_EQ(dec.stats().unknown_type, 1u);
}

TEST(SerialCodec, EncodeAndDecodeDoNotAllocate) {
  SerialEncoder enc;
  SerialDecoder dec;
  std::array<std::uint8_t, kSerialMaxWireBytes> w{};
  Decoded d;
  int ok = 0;
  svoc::test::MallocGuard guard;
  for (std::uint32_t s = 0; s < 1000; ++s) {
    const std::size_t n = enc.EncodeMeasurement(Meas(s), w.data());
    w[3] ^= (s % 7 == 0) ? 0x10 : 0x00;  // some damaged frames too
    for (std::size_t i = 0; i < n; ++i) ok += dec.Push(w[i], &d) == DecodeResult::kOk;
  }
  EXPECT_EQ(guard.Count(), 0u);
  EXPECT_GT(ok, 800);
}

}  // namespace
}  // namespace svoc::board
