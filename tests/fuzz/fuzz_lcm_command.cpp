// Fuzzes svoc-plant's SVOC_CMD handler path (plant_hil/app/plant_node.cpp OnCommand): command_t::decode,
// then io::FromLcm. Input: a sequence of messages (lcm_fuzz.hpp ForEachChunk).
// Invariants: the LCM codec round trip (lcm_fuzz.hpp); a rejected command (negative sample) leaves the
// Command untouched (the plant keeps the previous one) and is counted once; an accepted one is copied
// field for field, gates_enabled = (byte != 0).
#include <svoc_lcm/command_t.hpp>

#include "io_drivers/lcm/lcm_codec.hpp"
#include "tests/fuzz/lcm_fuzz.hpp"

using svoc::io::Command;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::uint64_t decode_errors = 0, rx = 0, calls = 0;
  Command held;  // the plant's newest command
  held.sample = 77;
  held.v_inv_ref_v = {1.0, 2.0, 3.0};
  held.gates_enabled = true;
  svoc::fuzz::ForEachChunk(data, size, [&](const std::uint8_t* d, std::size_t n) {
    ++calls;
    svoc_lcm::command_t msg{};
    Command c = held;
    if (!svoc::fuzz::LcmDecodeChecked(d, n, &msg) || !svoc::io::FromLcm(msg, &c)) {
      ++decode_errors;
      FUZZ_CHECK(std::memcmp(&c.sample, &held.sample, sizeof c.sample) == 0 &&
                     std::memcmp(c.v_inv_ref_v.data(), held.v_inv_ref_v.data(), sizeof c.v_inv_ref_v) == 0 &&
                     std::memcmp(c.modulation.data(), held.modulation.data(), sizeof c.modulation) == 0 &&
                     c.gates_enabled == held.gates_enabled,
                 "a rejected command changed the held command");
      return;
    }
    ++rx;
    FUZZ_CHECK(msg.sample >= 0 && c.sample == static_cast<std::uint64_t>(msg.sample), "sample");
    for (int x = 0; x < 3; ++x) {
      FUZZ_CHECK(std::memcmp(&c.v_inv_ref_v[x], &msg.v_inv_ref_v[x], sizeof(double)) == 0, "v_inv_ref_v");
      FUZZ_CHECK(std::memcmp(&c.modulation[x], &msg.modulation[x], sizeof(double)) == 0, "modulation");
    }
    FUZZ_CHECK(c.gates_enabled == (msg.gates_enabled != 0), "gates_enabled");
    held = c;
  });
  FUZZ_CHECK(decode_errors + rx == calls, "every message is either taken or counted as a decode error");
  return 0;
}
