// svoc-rt --frontend can --link can:...|canfd:...: the split control's host loop (docs/CONTROL_DESIGN.md
// section 13) on a CAN frame link: every board frame received goes to SplitCanHost, its reference and
// heartbeat frames go back at once (the board emulator waits for them in simulated time, so the run
// is lock-step). The scenario's setpoint events are applied at the board sample of each exchange.
// The run ends when the board's measurement of the last sample (stop_after_samples - 1, rounded down
// to an exchange) has been answered, on RequestStop(), or when no frame came for idle_timeout_ns.
// Run() is allocation-free per frame (SplitCanHost::OnFrame; setpoint events only at their sample).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "io_drivers/board/can_codec.hpp"
#include "rt_app/app/split_can_host.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::app {

class SplitFrameLink {
 public:
  virtual ~SplitFrameLink() = default;
  virtual bool Send(const board::CanFrame& f) noexcept = 0;     // false: dropped
  virtual bool Receive(board::CanFrame* f) noexcept = 0;        // non-blocking
  virtual void WaitReadable(std::int64_t timeout_ns) noexcept = 0;
};

struct SplitRtStats {
  std::uint64_t frames_rx = 0, frames_tx = 0, tx_dropped = 0, setpoint_events = 0;
  bool idle_timeout = false, stopped = false;
};

class SplitRtLoop {
 public:
  SplitRtLoop(SplitCanHost& host, SplitFrameLink& link, const sim::Scenario* sc, double ts_s,
              std::uint64_t stop_after_samples, std::int64_t idle_timeout_ns = 10'000'000'000LL)
      : host_(host), link_(link), sc_(sc), ts_s_(ts_s), stop_after_(stop_after_samples), idle_ns_(idle_timeout_ns) {}
  // 0: ended at stop_after_samples or by RequestStop(); 1: the link went idle.
  int Run();
  void RequestStop() noexcept { stop_.store(true, std::memory_order_relaxed); }
  const SplitRtStats& stats() const noexcept { return stats_; }
  const std::vector<std::string>& messages() const noexcept { return messages_; }

 private:
  SplitCanHost& host_;
  SplitFrameLink& link_;
  const sim::Scenario* sc_;
  double ts_s_;
  std::uint64_t stop_after_;
  std::int64_t idle_ns_;
  std::atomic<bool> stop_{false};
  SplitRtStats stats_;
  std::vector<std::string> messages_;
};

}  // namespace svoc::app
