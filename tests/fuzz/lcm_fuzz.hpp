// The generic part of the LCM message-handler fuzzers: decode exactly as the handlers do
// (msg.decode(buf, 0, len)), and check the codec's own invariants. A template over the generated
// message type, so a changed .lcm file needs no change here.
#pragma once

#include <cstdint>
#include <vector>

#include "tests/fuzz/fuzz_util.hpp"

namespace svoc::fuzz {

// True if `data` decodes as Msg. Then: decode consumed n <= size bytes, n == getEncodedSize(), and
// encoding the decoded message gives back exactly those n bytes (LCM's encoding is canonical).
template <class Msg>
bool LcmDecodeChecked(const std::uint8_t* data, std::size_t size, Msg* msg) {
  if (size > 1 << 20) return false;
  const int n = msg->decode(data, 0, static_cast<int>(size));
  if (n < 0) return false;
  FUZZ_CHECK(static_cast<std::size_t>(n) <= size, "decode consumed %d of %zu bytes", n, size);
  FUZZ_CHECK(n == msg->getEncodedSize(), "decoded %d bytes, encoded size %d", n, msg->getEncodedSize());
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(n));
  FUZZ_CHECK(msg->encode(buf.data(), 0, n) == n, "re-encode failed");
  FUZZ_CHECK(std::memcmp(buf.data(), data, buf.size()) == 0, "re-encoding differs from the input");
  Msg again{};
  FUZZ_CHECK(again.decode(buf.data(), 0, n) == n, "re-decode failed");
  return true;
}

// Splits the input into messages: [u16 LE length][bytes]..., so that one input drives a handler with
// a sequence of messages (the handlers keep state between them).
template <class F>
void ForEachChunk(const std::uint8_t* data, std::size_t size, F f) {
  Reader in(data, size);
  std::vector<std::uint8_t> chunk;
  while (!in.empty()) {
    std::size_t len = in.U16();
    if (len > in.left()) len = in.left();
    chunk.assign(len, 0);  // exact-size heap copy: ASan sees reads past the message
    in.Bytes(chunk.data(), len);
    f(chunk.data(), chunk.size());
  }
}

}  // namespace svoc::fuzz
