// The [rt] (svoc-rt process) and [hil] (LCM buses, svoc-plant process) tables of config/svoc.toml.
// Every key is required and range-checked; unknown keys are rejected (config_reader.hpp).
// NOT real-time safe (start-up only).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rt_app/config/config_reader.hpp"

namespace svoc::app {

struct RtConfig {
  std::string clock = "lockstep";        // "lockstep" | "wallclock"
  std::int64_t period_ns = 50000;        // wall-clock period
  int fifo_priority = 80;                // SCHED_FIFO priority of the controller thread; 0 = none
  std::vector<int> cpus;                 // controller thread affinity; empty = none
  int io_fifo_priority = 0;              // LCM I/O thread
  int lockstep_fifo_priority = 0;        // the same two in lock-step (simulated time)
  int lockstep_io_fifo_priority = 0;
  std::vector<int> io_cpus;
  std::string lcm_io = "auto";           // "auto" | "inline" | "thread" (lcm_frontend.hpp)
  bool lock_memory = true;
  std::int64_t prefault_heap_kb = 0;
  std::int64_t prefault_stack_kb = 0;
  int max_consecutive_overruns = 10;
  std::int64_t lockstep_timeout_ms = 100;
  int max_consecutive_stalls = 100;
  int meas_timeout_periods = 3;            // wall clock: trip after this many periods without a measurement
  std::int64_t lockstep_meas_timeout_ms = 2000;  // lock-step: trip after this long without a measurement
  std::int64_t stream_restart_samples = 100;  // a counter jump back by more than this = a restarted sender
  int log_queue_batches = 4096;            // --log: events buffered for the log thread (slow disk)
  int telemetry_decimate = 20;
  bool telemetry_full = true;
  double status_hz = 10.0;
  bool accept_degraded = false;
};

struct HilConfig {
  std::string control_url, ops_url;
  bool allow_lan = false;               // a udpm URL with ttl > 0 is refused unless true
  std::string plant_clock = "lockstep";
  int plant_fifo_priority = 0;
  std::vector<int> plant_cpus;
  std::int64_t plant_retransmit_ms = 100;
  double plant_give_up_s = 10.0;
};

// [split]: the split control over a CAN / CAN FD link (docs/CONTROL_DESIGN.md section 13; svoc-sim's
// link model). Optional table: these defaults when it is absent.
struct SplitTableConfig {
  std::string link = "per-sample";   // svoc-sim's default --link (io_drivers/board/split_budget.hpp forms)
  int hold_exchanges = 3;            // the board holds a reference this many exchanges, then goes stale
  double host_allowance_s = 250e-6;  // the host's receive + step + send in the latency budget, s
  double max_load = 0.8;             // the highest bus load the exchange rate may need (0..1)
  double slow_path_budget_s = 1.4e-3;  // the regulator stays on the host while D T_x + N T_x / 2 is within it
};

RtConfig LoadRtConfig(config::TableReader& rt);   // calls Finish()
SplitTableConfig LoadSplitConfig(config::TableReader& r);  // calls Finish()
// [rt] lcm_io resolved for the clock: true = the loop thread does the LCM socket I/O itself.
inline bool LcmIoInline(const RtConfig& rt) {
  return rt.lcm_io == "inline" || (rt.lcm_io == "auto" && rt.clock == "lockstep");
}

// Upper bound of [rt] log_queue_batches: 65536 events of 11.3 kB (a full telemetry batch) = 742 MB of ring.
inline constexpr std::int64_t kMaxLogQueueBatches = 65536;
// The memory svoc-rt allocates (and, with lock_memory, locks) at start for these settings: the
// pre-faulted heap (prefault_heap_kb) and, when logging, the log ring (log_ring_bytes). "" if both
// fit in half of `mem_available_bytes` (MemAvailable: the rest is the machine's), else the message
// naming the keys, the sizes and the fix. 0 available = unknown: not checked.
std::string CheckMemoryFits(const RtConfig& rt, std::uint64_t log_ring_bytes, std::uint64_t mem_available_bytes);
HilConfig LoadHilConfig(config::TableReader& hil);  // calls Finish()

}  // namespace svoc::app
