// svoc-rt's half of the split control on a CAN / CAN FD link, sans-IO (docs/CONTROL_DESIGN.md
// section 13, docs/BOARD_PROTOCOL.md section 9): the board's measurement frames in, per exchange
// control::SplitHost's step on the decoded phasors (what the wire delivered: protocol v2's codec,
// k widened against the last sample), the reference frames of n0 = k + D out, and a v2 controller
// heartbeat (PROTO_VERSION 2, this link mode) every 200 board samples (10 ms at 20 kHz). A board
// STATUS with TRIP_LATCHED trips the controller (TripCause::kBoardTrip), as in the simulator's link
// model (rt_app/sim/split_bench.cpp), whose host half this is, step for step.
// The constructor allocates (the controller); OnFrame() is noexcept and allocation-free.
#pragma once

#include <cstdint>

#include "io_drivers/board/can_codec.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "io_drivers/board/split_budget.hpp"
#include "rt_app/control/split_host.hpp"

namespace svoc::app {

// The frames to send after one received frame (a reference and possibly a heartbeat).
struct SplitHostTx {
  int n = 0;
  board::CanFrame frames[board::core::kSplitRefFrames + 1];
};

class SplitCanHost {
 public:
  SplitCanHost(control::ControllerKind kind, const control::ControllerParams& cp, const board::SplitExchange& ex,
               board::core::SplitVariant variant);

  // One received CAN frame (any id; the split measurement ids are used, the rest ignored).
  const SplitHostTx& OnFrame(const board::CanFrame& f) noexcept;

  control::SplitHost& host() noexcept { return host_; }
  control::Controller& controller() noexcept { return host_.controller(); }
  const board::core::SplitRxCounters& rx_counters() const noexcept { return dec_.counters(); }
  std::uint64_t exchanges() const noexcept { return host_.exchanges(); }
  std::uint64_t last_sample() const noexcept { return last_k_; }
  std::uint64_t heartbeats_sent() const noexcept { return heartbeats_; }

 private:
  void Exchange(const board::core::SplitMeasurement& m) noexcept;

  control::SplitHost host_;
  board::core::SplitVariant variant_;
  float kp_v_;
  board::core::SplitDecoder dec_{};
  board::core::SplitEncoder enc_{};
  board::CanEncoder hb_enc_;
  SplitHostTx tx_{};
  std::uint64_t last_k_ = 0, next_hb_k_ = 0, heartbeats_ = 0;
};

}  // namespace svoc::app
