// svoc-rt's ops bridge: everything its non-RT service thread does on the OPS bus.
//   SVOC_SETPOINT, SVOC_RESET -> verified (verified_message.hpp) -> SPSC queue -> RT thread
//   RT thread -> acks (SVOC_SETPOINT_ACK, SVOC_RESET_ACK), telemetry (SVOC_TELEM, and SVOC_TELEM_FULL in
//                batches of 20), status (SVOC_STATUS_RT, signed, status_hz) from a counters snapshot
//   SVOC_STATUS_PLANT (LCM plant only) -> the plant's signed end of run stops this one (run_end.hpp)
// NOT real-time safe (LCM, allocation, printing): the service thread only.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/status_t.hpp>
#include <svoc_lcm/telemetry_batch_t.hpp>
#include <svoc_lcm/telemetry_t.hpp>

#include "io_drivers/lcm/lcm_channels.hpp"
#include "io_drivers/lcm/lcm_codec.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "rt_app/app/log_writer.hpp"
#include "rt_app/app/node_shared.hpp"
#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/security/auth.hpp"
#include "rt_app/security/run_end.hpp"

namespace svoc::app {

// Everything svoc-rt's status (and its end-of-run summary) reports, read at one moment.
struct NodeSnapshot {
  std::int8_t state = 0;     // status_t.state as the run sets it (0 starting, 1 running, 3 / 4 ended)
  bool runner_tripped = false;  // the overrun policy's latched safe state
  std::uint32_t degraded = 0;
  bool lock_step = true;
  std::int64_t sample = -1;  // the last sample stepped
  double t_s = 0.0;
  std::uint64_t cycles = 0, overruns = 0, stalls = 0;  // stalls: lock-step timeouts + wall-clock silent periods
  std::uint32_t overruns_consecutive_max = 0;
  control::TripInfo trip;
  std::int8_t ctrl_mode = 0;
  std::uint64_t resets = 0, meas_timeouts = 0, sessions = 0, duplicates = 0, meas_rejected = 0;
  io::FrontEndStats fe;  // as of the last step
  std::uint64_t telemetry_dropped = 0, setpoints_accepted = 0, setpoints_rejected = 0;
  std::uint64_t ops_decode_errors = 0, ops_fragments_dropped = 0;
  bool logging = false;
  LogWriterStats log{};
  std::int32_t latency_p99_ns = 0, latency_max_ns = 0, compute_p99_ns = 0, compute_max_ns = 0;
  rt::MemoryUse mem{};
  security::AuthCounts auth;
  std::int8_t stop_cause = 0;
  int stop_signal = 0;
};

// One SVOC_STATUS_RT from a snapshot (unsigned). Pure.
void FillStatus(const NodeSnapshot& s, std::int64_t seq, std::int64_t utime, svoc_lcm::status_t* st);
// One telemetry_t from one RT-thread sample. Pure.
void FillTelemetry(const TelemetrySample& s, std::int64_t seq, std::int64_t dropped, std::int64_t utime,
                   svoc_lcm::telemetry_t* o);

// SVOC_TELEM_FULL: samples gathered into batches of kBatch, flushed when full or when a slow run
// has held samples for kIdlePolls service-thread polls (~50 ms).
class TelemetryBatcher {
 public:
  static constexpr int kBatch = 20;
  static constexpr int kIdlePolls = 50;
  // publish(batch): returns false if the publish failed (counted).
  explicit TelemetryBatcher(std::function<bool(const svoc_lcm::telemetry_batch_t&)> publish)
      : publish_(std::move(publish)), batch_(std::make_unique<svoc_lcm::telemetry_batch_t>()) {}
  void Add(const TelemetrySample& s, std::int64_t dropped);
  void Flush();
  void Poll() {
    if (batch_->count && ++idle_polls_ > kIdlePolls) Flush();
  }
  std::uint64_t publish_errors() const { return publish_errors_; }
  std::int64_t batches() const { return seq_; }

 private:
  std::function<bool(const svoc_lcm::telemetry_batch_t&)> publish_;
  std::unique_ptr<svoc_lcm::telemetry_batch_t> batch_;
  std::int64_t seq_ = 0;
  int idle_polls_ = 0;
  std::uint64_t publish_errors_ = 0;
};

struct OpsBridgeOptions {
  double status_hz = 10.0;
  bool quiet = false;
  bool plant_status = false;  // receive SVOC_STATUS_PLANT (the front end is the LCM plant)
  io::lcm_channels::InverterChannels ch;  // this inverter's channels (a microgrid run: suffixed)
  std::string key_file;                   // where this process's key came from (for messages)
};

class OpsBridge {
 public:
  // ops: publishes; rx: receives (null: memq://, nothing received); verifier / signer null: unchecked
  // / unsigned; log null: no --log. snapshot: the node's counters now. request_peer_stop: the plant
  // announced its end (true if that was the first stop cause).
  OpsBridge(const OpsBridgeOptions& o, lcm::LCM& ops, io::UdpmReceiver* rx, security::Verifier* verifier,
            security::Signer* signer, LogWriter* log, NodeShared& shared, std::function<NodeSnapshot()> snapshot,
            std::function<bool()> request_peer_stop);
  void Subscribe();
  // The service loop: until shared.rt_done, then the last telemetry and 3 final statuses.
  void Run();

  void OnSetpoint(const std::uint8_t* data, std::size_t size, std::string_view channel);
  void OnReset(const std::uint8_t* data, std::size_t size, std::string_view channel);
  void OnPlantStatus(const std::uint8_t* data, std::size_t size, std::string_view channel);
  void Drain();  // telemetry and acks from the RT thread
  void PublishStatus();
  const std::string& stop_detail() const { return stop_detail_; }  // after Run()

 private:
  void DrainResetAcks();
  void DrainSetpointAcks();
  void JudgePlantKey(security::Reason r);  // a plant status that failed this process's key
  template <typename M>
  void Log(const char* channel, const M& msg) noexcept {
    if (log_) log_->Push(channel, msg, io::UtimeNow());
  }

  OpsBridgeOptions o_;
  lcm::LCM* ops_;
  io::UdpmReceiver* rx_;
  security::Verifier* verifier_;
  security::Signer* signer_;
  LogWriter* log_;
  NodeShared* sh_;
  std::function<NodeSnapshot()> snapshot_;
  std::function<bool()> request_peer_stop_;
  security::RateLimitedLog auth_log_;
  bool plant_trusted_ = false;      // a plant status verified with this process's key
  int plant_key_rejections_ = 0;    // plant statuses failing it before the first measurement
  TelemetryBatcher batcher_;
  svoc_lcm::telemetry_t tm_{};
  svoc_lcm::status_t st_{};
  std::int64_t status_seq_ = 0;
  std::int8_t printed_cause_ = 0;
  std::string stop_detail_;
};

}  // namespace svoc::app
