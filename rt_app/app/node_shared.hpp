// What svoc-rt's RT thread (control_cycle.hpp) and its service thread (ops_bridge.hpp) share: the
// bounded SPSC queues between them and the counters the RT thread publishes (single writer, relaxed
// atomics, readable from any thread). Nothing here blocks or allocates after construction.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "io_drivers/frontend.hpp"
#include "rt_app/control/controller.hpp"
#include "rt_app/runtime/spsc_queue.hpp"

namespace svoc::app {

struct TelemetrySample {  // one cycle, RT -> service thread
  io::Measurement m;
  control::ControllerOutputs out;
  control::Telemetry tel;
  std::int32_t wake_latency_ns = 0, compute_ns = 0;
  std::uint64_t overruns = 0;
  bool full = false, live = false;  // publish on SVOC_TELEM_FULL / SVOC_TELEM
  // Sequence numbers assigned on the RT thread for every sample meant for a channel, so a sample
  // dropped at the queue shows as a gap in the receiver's sequence.
  std::int64_t full_seq = -1, live_seq = -1;
};

struct SetpointRequest {
  std::int64_t seq = 0;
  control::PowerSetpoint sp;
};
struct SetpointAck {
  std::int64_t seq = 0;
  std::uint64_t sample = 0;
  control::SetpointCheck chk;
  bool queue_full = false;
};

struct ResetRequest {
  std::int64_t seq = 0;
};
struct ResetAck {
  std::int64_t seq = 0;
  std::int64_t sample = -1;
  bool accepted = false;
  std::int8_t error = 0;  // reset_ack_t.error
  std::int8_t cleared = 0;
};

// The controller's latched trip and mode, published by the RT thread when they change.
class TripMirror {
 public:
  // The mode every call; the trip when its cause changed (RT thread).
  void Publish(const control::Telemetry& t) noexcept {
    mode_.store(static_cast<std::int8_t>(t.mode), std::memory_order_relaxed);
    if (t.trip.cause == published_) return;
    published_ = t.trip.cause;
    phase_.store(static_cast<std::int8_t>(t.trip.phase), std::memory_order_relaxed);
    value_.store(t.trip.value, std::memory_order_relaxed);
    limit_.store(t.trip.limit, std::memory_order_relaxed);
    sample_.store(static_cast<std::int64_t>(t.trip.sample), std::memory_order_relaxed);
    reached_.store(t.trip.reached, std::memory_order_relaxed);
    what_.store(t.trip.what, std::memory_order_relaxed);
    cause_.store(static_cast<std::int8_t>(t.trip.cause), std::memory_order_release);
  }
  control::TripInfo Load() const noexcept {
    control::TripInfo t;
    t.cause = static_cast<control::TripCause>(cause_.load(std::memory_order_acquire));
    t.phase = phase_.load(std::memory_order_relaxed);
    t.value = value_.load(std::memory_order_relaxed);
    t.limit = limit_.load(std::memory_order_relaxed);
    t.sample = static_cast<std::uint64_t>(sample_.load(std::memory_order_relaxed));
    t.reached = reached_.load(std::memory_order_relaxed);
    t.what = what_.load(std::memory_order_relaxed);
    return t;
  }
  std::int8_t mode() const noexcept { return mode_.load(std::memory_order_relaxed); }

 private:
  control::TripCause published_ = control::TripCause::kNone;  // RT thread only
  std::atomic<std::int8_t> cause_{0}, phase_{-1}, mode_{0};
  std::atomic<double> value_{0.0}, limit_{0.0};
  std::atomic<std::int64_t> sample_{0};
  std::atomic<bool> reached_{false};
  std::atomic<const char*> what_{nullptr};
};

// The front end's counters as of the last cycle (the front end's own are the RT thread's).
class FrontEndMirror {
 public:
  void Store(const io::FrontEndStats& s) noexcept {
    rx_.store(s.rx, std::memory_order_relaxed);
    tx_.store(s.tx, std::memory_order_relaxed);
    rx_dropped_.store(s.rx_dropped, std::memory_order_relaxed);
    tx_dropped_.store(s.tx_dropped, std::memory_order_relaxed);
    decode_.store(s.decode_errors, std::memory_order_relaxed);
    gaps_.store(s.counter_gaps, std::memory_order_relaxed);
    frags_.store(s.fragments_dropped, std::memory_order_relaxed);
  }
  io::FrontEndStats Load() const noexcept {
    io::FrontEndStats s;
    s.rx = rx_.load(std::memory_order_relaxed);
    s.tx = tx_.load(std::memory_order_relaxed);
    s.rx_dropped = rx_dropped_.load(std::memory_order_relaxed);
    s.tx_dropped = tx_dropped_.load(std::memory_order_relaxed);
    s.decode_errors = decode_.load(std::memory_order_relaxed);
    s.counter_gaps = gaps_.load(std::memory_order_relaxed);
    s.fragments_dropped = frags_.load(std::memory_order_relaxed);
    return s;
  }

 private:
  std::atomic<std::uint64_t> rx_{0}, tx_{0}, rx_dropped_{0}, tx_dropped_{0}, decode_{0}, gaps_{0}, frags_{0};
};

inline void Inc(std::atomic<std::uint64_t>& a) noexcept {
  a.store(a.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

struct NodeShared {
  std::unique_ptr<rt::SpscQueue<TelemetrySample, 8192>> telem_q = std::make_unique<rt::SpscQueue<TelemetrySample, 8192>>();
  rt::SpscQueue<SetpointRequest, 64> sp_q;
  rt::SpscQueue<SetpointAck, 64> ack_q;
  rt::SpscQueue<ResetRequest, 16> reset_q;
  rt::SpscQueue<ResetAck, 16> reset_ack_q;
  std::atomic<std::int8_t> state{0};  // status_t.state
  std::atomic<bool> rt_done{false};
  // RT thread (single writer).
  std::atomic<std::int64_t> last_sample{-1};
  std::atomic<double> last_t_s{0.0};
  std::atomic<std::uint64_t> sp_accepted{0}, sp_rejected{0}, resets{0};
  TripMirror trip;
  FrontEndMirror fe;
  // Service thread (single writer).
  std::atomic<std::uint64_t> sp_rejected_queue{0}, ops_decode_errors{0};
};

}  // namespace svoc::app
