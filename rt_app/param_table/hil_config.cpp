#include "rt_app/param_table/hil_config.hpp"

#include "io_drivers/board/split_budget.hpp"

#include "rt_app/runtime/process_setup.hpp"
#include "rt_app/security/auth_config.hpp"

namespace svoc::app {
namespace {
std::vector<int> Cpus(config::TableReader& r, std::string_view key) {
  const std::string s = r.String(key);
  std::vector<int> v;
  if (!rt::ParseCpuList(s, &v)) r.Fail(key, "not a CPU list (\"\", \"1\", \"0,1\" or \"0-1\"): \"" + s + "\"");
  return v;
}
}  // namespace

RtConfig LoadRtConfig(config::TableReader& r) {
  RtConfig c;
  c.clock = r.String("clock", {"lockstep", "wallclock"});
  c.period_ns = r.Integer("period_ns", 10000, 10'000'000);
  c.fifo_priority = static_cast<int>(r.Integer("fifo_priority", 0, 99));
  c.cpus = Cpus(r, "cpus");
  c.io_fifo_priority = static_cast<int>(r.Integer("io_fifo_priority", 0, 99));
  c.io_cpus = Cpus(r, "io_cpus");
  c.lockstep_fifo_priority = static_cast<int>(r.Integer("lockstep_fifo_priority", 0, 99));
  c.lockstep_io_fifo_priority = static_cast<int>(r.Integer("lockstep_io_fifo_priority", 0, 99));
  c.lcm_io = r.String("lcm_io", {"auto", "inline", "thread"});
  c.lock_memory = r.Bool("lock_memory");
  c.prefault_heap_kb = r.Integer("prefault_heap_kb", 0, 4 * 1024 * 1024);
  c.prefault_stack_kb = r.Integer("prefault_stack_kb", 0, 8 * 1024);
  c.max_consecutive_overruns = static_cast<int>(r.Integer("max_consecutive_overruns", 1, 1'000'000));
  c.lockstep_timeout_ms = r.Integer("lockstep_timeout_ms", 1, 60'000);
  c.max_consecutive_stalls = static_cast<int>(r.Integer("max_consecutive_stalls", 0, 1'000'000));
  c.meas_timeout_periods = static_cast<int>(r.Integer("meas_timeout_periods", 1, 1'000'000));
  c.lockstep_meas_timeout_ms = r.Integer("lockstep_meas_timeout_ms", 1, 600'000);
  c.stream_restart_samples = r.Integer("stream_restart_samples", 1, 1'000'000'000);
  c.log_queue_batches = static_cast<int>(r.Integer("log_queue_batches", 16, kMaxLogQueueBatches));
  c.telemetry_decimate = static_cast<int>(r.Integer("telemetry_decimate", 1, 100'000));
  c.telemetry_full = r.Bool("telemetry_full");
  c.status_hz = r.Number("status_hz", 0.1, 1000.0, "Hz");
  c.accept_degraded = r.Bool("accept_degraded");
  r.Finish();
  return c;
}

std::string CheckMemoryFits(const RtConfig& rt, std::uint64_t log_ring_bytes, std::uint64_t mem_available_bytes) {
  if (mem_available_bytes == 0) return "";
  const std::uint64_t heap = static_cast<std::uint64_t>(rt.prefault_heap_kb) * 1024;
  const std::uint64_t need = heap + log_ring_bytes, allowed = mem_available_bytes / 2;
  if (need <= allowed) return "";
  auto mib = [](std::uint64_t b) { return std::to_string(b >> 20) + " MiB"; };
  return "[rt] prefault_heap_kb (" + mib(heap) + ")" +
         (log_ring_bytes ? " + the --log ring of log_queue_batches = " + std::to_string(rt.log_queue_batches) +
                               " events (" + mib(log_ring_bytes) + ")"
                         : std::string()) +
         " = " + mib(need) + " does not fit in half of the memory available on this machine (" +
         mib(mem_available_bytes) + " available): lower them";
}

HilConfig LoadHilConfig(config::TableReader& r) {
  HilConfig c;
  c.allow_lan = r.Bool("allow_lan");
  // Parsed once (io_drivers/lcm/lcm_url.hpp); every process is given the canonical text, so what was
  // checked here is what LCM uses.
  const security::BusUrls b = security::CheckHilBusUrls(r, "control_url", "ops_url", c.allow_lan);
  c.control_url = b.control.text;
  c.ops_url = b.ops.text;
  c.plant_clock = r.String("plant_clock", {"lockstep", "wallclock"});
  c.plant_fifo_priority = static_cast<int>(r.Integer("plant_fifo_priority", 0, 99));
  c.plant_cpus = Cpus(r, "plant_cpus");
  c.plant_retransmit_ms = r.Integer("plant_retransmit_ms", 1, 60'000);
  c.plant_give_up_s = r.Number("plant_give_up_s", 0.1, 3600.0, "s");
  r.Finish();
  return c;
}

SplitTableConfig LoadSplitConfig(config::TableReader& r) {
  SplitTableConfig c;
  c.link = r.String("link");
  board::LinkSpec spec;
  std::string err;
  if (!board::ParseLinkSpec(c.link, &spec, &err)) throw config::ConfigError(r.Where("link") + ": " + r.Key("link") + ": " + err);
  c.hold_exchanges = static_cast<int>(r.Integer("hold_exchanges", 1, 100));
  c.host_allowance_s = r.Number("host_allowance_us", 0.0, 10000.0, "us") * 1e-6;
  c.max_load = r.Number("max_load", 0.1, 1.0, "");
  c.slow_path_budget_s = r.NumberOr("slow_path_budget_ms", 1.4, 0.0, 100.0, "ms") * 1e-3;
  r.Finish();
  return c;
}

}  // namespace svoc::app
