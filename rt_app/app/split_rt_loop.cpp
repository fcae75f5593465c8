#include "rt_app/app/split_rt_loop.hpp"

#include "rt_app/runtime/monotonic.hpp"
#include "rt_app/sim/setpoint_player.hpp"

namespace svoc::app {

int SplitRtLoop::Run() {
  static const sim::Scenario kNoScenario{};
  sim::SetpointPlayer player(sc_ ? *sc_ : kNoScenario);
  const std::uint64_t div = static_cast<std::uint64_t>(host_.host().timing().divider);
  // The last exchange sample the board runs: the largest multiple of N below stop_after.
  const std::uint64_t last_exchange = stop_after_ > 0 ? (stop_after_ - 1) / div * div : ~0ull;
  std::uint64_t exchanges_before = host_.exchanges();
  std::int64_t last_rx = rt::MonotonicNs();
  messages_.reserve(64);
  while (!stop_.load(std::memory_order_relaxed)) {
    board::CanFrame f;
    if (!link_.Receive(&f)) {
      if (rt::MonotonicNs() - last_rx > idle_ns_) {
        stats_.idle_timeout = true;
        return 1;
      }
      link_.WaitReadable(100'000'000);
      continue;
    }
    last_rx = rt::MonotonicNs();
    ++stats_.frames_rx;
    // The setpoint events due by this exchange, before the controller's step (as svoc-sim at sample k).
    if (sc_ && host_.exchanges() == exchanges_before) {
      const double t_next = static_cast<double>(host_.exchanges() * div) * ts_s_;
      stats_.setpoint_events += static_cast<std::uint64_t>(player.Apply(t_next, host_.controller(), &messages_));
    }
    const SplitHostTx& tx = host_.OnFrame(f);
    for (int j = 0; j < tx.n; ++j) {
      if (link_.Send(tx.frames[j])) {
        ++stats_.frames_tx;
      } else {
        ++stats_.tx_dropped;
      }
    }
    if (host_.exchanges() != exchanges_before) {
      exchanges_before = host_.exchanges();
      if (host_.last_sample() >= last_exchange) return 0;
    }
  }
  stats_.stopped = true;
  return 0;
}

}  // namespace svoc::app
