// Fuzzes svoc-rt's SVOC_MEAS handler path (io_drivers/lcm/lcm_frontend.cpp OnMeasurement):
// measurement_t::decode, then io::FromLcm. Input: a sequence of messages (lcm_fuzz.hpp ForEachChunk).
// Invariants: the LCM codec round trip (lcm_fuzz.hpp); a message FromLcm rejects (negative sample) is
// counted as one decode error and leaves the Measurement untouched; an accepted one is copied field
// for field (no value changed on the way).
#include <svoc_lcm/measurement_t.hpp>

#include "io_drivers/lcm/lcm_codec.hpp"
#include "tests/fuzz/lcm_fuzz.hpp"

using svoc::io::Measurement;

namespace {
bool Same(const Measurement& a, const Measurement& b) {
  return std::memcmp(&a.sample, &b.sample, sizeof a.sample) == 0 && std::memcmp(&a.t_s, &b.t_s, sizeof a.t_s) == 0 &&
         std::memcmp(a.i_inv_a.data(), b.i_inv_a.data(), sizeof a.i_inv_a) == 0 &&
         std::memcmp(a.v_pcc_v.data(), b.v_pcc_v.data(), sizeof a.v_pcc_v) == 0 &&
         std::memcmp(a.v_grid_v.data(), b.v_grid_v.data(), sizeof a.v_grid_v) == 0 &&
         std::memcmp(&a.v_dc_v, &b.v_dc_v, sizeof a.v_dc_v) == 0 && a.board_status == b.board_status &&
         a.rx_time_ns == b.rx_time_ns;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::uint64_t decode_errors = 0, rx = 0, calls = 0;
  svoc::fuzz::ForEachChunk(data, size, [&](const std::uint8_t* d, std::size_t n) {
    ++calls;
    svoc_lcm::measurement_t msg{};
    Measurement m;
    m.sample = 0xDEADBEEF;
    m.t_s = -7.0;
    m.board_status = 0x5A5A;
    m.rx_time_ns = 42;
    const Measurement before = m;
    if (!svoc::fuzz::LcmDecodeChecked(d, n, &msg) || !svoc::io::FromLcm(msg, &m)) {
      ++decode_errors;
      FUZZ_CHECK(Same(m, before), "a rejected measurement changed the output");
      return;
    }
    ++rx;
    FUZZ_CHECK(msg.sample >= 0 && m.sample == static_cast<std::uint64_t>(msg.sample), "sample");
    FUZZ_CHECK(std::memcmp(&m.t_s, &msg.t_s, sizeof m.t_s) == 0, "t_s");
    for (int x = 0; x < 3; ++x) {
      FUZZ_CHECK(std::memcmp(&m.i_inv_a[x], &msg.i_inv_a[x], sizeof(double)) == 0, "i_inv_a");
      FUZZ_CHECK(std::memcmp(&m.v_pcc_v[x], &msg.v_pcc_v[x], sizeof(double)) == 0, "v_pcc_v");
      FUZZ_CHECK(std::memcmp(&m.v_grid_v[x], &msg.v_grid_v[x], sizeof(double)) == 0, "v_grid_v");
    }
    FUZZ_CHECK(std::memcmp(&m.v_dc_v, &msg.v_dc_v, sizeof m.v_dc_v) == 0, "v_dc_v");
    FUZZ_CHECK(m.board_status == static_cast<std::uint32_t>(msg.board_status), "board_status");
    FUZZ_CHECK(m.rx_time_ns == 42, "rx_time_ns is the front end's, not the message's");
  });
  FUZZ_CHECK(decode_errors + rx == calls, "every message is either received or counted as a decode error");
  return 0;
}
