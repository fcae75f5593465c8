// What both svoc-plant nodes (the single-inverter PlantNode, plant_node.cpp, and the microgrid node,
// microgrid_node.hpp) share on LCM: the control bus (LCM publisher, the bounded receiver, the
// measurement sender), the ops bus (publisher; receiver when it is udpm), the bench key (verifier
// and signer) and its rate-limited rejection log; the verified SVOC_GRID_EVENT path, svoc-rt's
// status judged, and the plant's status_t. Each node subscribes its own channels after Open().
// NOT real-time safe (opens sockets, LCM publishes allocate), as the nodes themselves.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>
#include <svoc_lcm/status_t.hpp>

#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"
#include "plant_hil/app/plant_node.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/security/run_end.hpp"

namespace svoc::rt {
class LatencyHistogram;
}

namespace svoc::plant_app {

// p50 / p99 / p99.9 / max of a latency histogram in us (PlantSummary's command latencies).
CommandLatency Percentiles(const rt::LatencyHistogram& h);

class PlantBuses {
 public:
  explicit PlantBuses(const PlantNodeOptions& o) : o_(o) {}

  // The buses and the key; the kernel drops `own_channels` (the node's own measurements coming back
  // on the group; empty: none). False with *error set (what is missing, how to get it).
  bool Open(const std::vector<std::string>& own_channels, std::string* error);

  lcm::LCM& control() { return *bus_; }
  io::UdpmReceiver& control_rx() { return *bus_rx_; }
  io::UdpmReceiver* ops_rx() { return ops_rx_.get(); }
  io::UdpmSender& meas_tx() { return *meas_tx_; }
  bool has_ops() const { return ops_ != nullptr; }
  lcm::LCM& ops() { return *ops_; }  // has_ops() only
  security::Verifier* verifier() { return verifier_.get(); }
  const security::Verifier* verifier() const { return verifier_.get(); }
  // LCM fragments dropped unread on both buses.
  std::uint64_t fragments_dropped() const;

  // Waits up to timeout_ms for anything on either bus, then handles it.
  void Pump(int timeout_ms);

  // SVOC_GRID_EVENT, verified with the bench key (security/verified_message.hpp; a rejection is acked
  // with its error), then: a grid-emulator event is judged and scheduled into *lcm_sc from
  // next_free_sample (grid_event_msg.hpp) and acked; a breaker operation (grid_event_t.breaker) goes
  // to on_breaker(e, ack), which answers it (PublishAck, now or at its sample).
  using BreakerHandler = std::function<void(const svoc_lcm::grid_event_t&, svoc_lcm::grid_event_ack_t&)>;
  void OnGridEvent(const std::uint8_t* data, std::size_t size, std::string_view channel, double ts_s,
                   std::uint64_t next_free_sample, sim::Scenario* lcm_sc, PlantSummary* sum,
                   const BreakerHandler& on_breaker);
  void PublishAck(const svoc_lcm::grid_event_ack_t& ack);

  // An svoc-rt's status (SVOC_STATUS_RT, SVOC_STATUS_RT_k) checked with `verifier` (null:
  // unchecked): undecodable ones counted in sum->decode_errors, rejections logged (rate limited).
  app::PeerStatus JudgeRtStatus(security::Verifier* verifier, const std::uint8_t* data, std::size_t size,
                                std::string_view channel, PlantSummary* sum);

  // The plant's status_t from the run's summary (role, state, clock, sample, counters, stop, memory);
  // the node adds what only it knows (tx, commands_rejected, tripped) before PublishStatus.
  svoc_lcm::status_t Status(const PlantSummary& sum, std::int8_t state, std::uint64_t sample, double ts_s);
  // Signed with the bench key and published on SVOC_STATUS_PLANT (nothing without an ops bus).
  void PublishStatus(svoc_lcm::status_t* st);

 private:
  PlantNodeOptions o_;
  std::unique_ptr<lcm::LCM> bus_, ops_;  // publish only
  std::unique_ptr<io::UdpmReceiver> bus_rx_, ops_rx_;
  std::unique_ptr<io::UdpmSender> meas_tx_;  // measurements: every step, without LCM's per-message allocation
  std::unique_ptr<security::Verifier> verifier_;  // null: require_auth = false
  std::unique_ptr<security::Signer> signer_;
  security::RateLimitedLog auth_log_;
  std::int64_t status_seq_ = 0;
};

}  // namespace svoc::plant_app
