// The host side's bridge between protocol v2's split frames (io_drivers/board/core/split_frames.hpp,
// the board core's freestanding codec, which the host uses as well) and the CAN frames of the
// SocketCAN transport (can_codec.hpp CanFrame). FD split frames are sent with bit-rate switching.
// Pure, allocation-free.
#pragma once

#include <cstdint>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/core/split_frames.hpp"

namespace svoc::board {

inline CanFrame ToCanFrame(const core::SplitFrame& s) noexcept {
  CanFrame f;
  f.id = s.id;
  f.len = s.len;
  f.fd = s.fd;
  f.brs = s.fd;
  for (int k = 0; k < s.len && k < 64; ++k) f.data[static_cast<std::size_t>(k)] = s.data[k];
  return f;
}

// A received frame for SplitDecoder::OnFrame (lengths above 64 are cut; the decoder checks the length).
inline core::SplitFrame FromCanFrame(const CanFrame& f) noexcept {
  core::SplitFrame s;
  s.id = f.id;
  s.len = f.len > 64 ? std::uint8_t{64} : f.len;
  s.fd = f.fd;
  for (int k = 0; k < s.len; ++k) s.data[k] = f.data[static_cast<std::size_t>(k)];
  return s;
}

}  // namespace svoc::board
