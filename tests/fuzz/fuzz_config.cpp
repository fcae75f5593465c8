// Fuzzes the parameter-table parser: the whole text as config/svoc.toml, parsed by toml++
// (config::ParseString) and loaded exactly as every program does (rt_app/param_table/param_table.hpp, with
// svoc-rt's needs): [controller] LoadControllerParams, [plant] LoadPlantConfig, [rt] LoadRtConfig,
// [hil] LoadHilConfig, [security] when present, Finish(), the cross-table checks.
// Invariants: the only exception is config::ConfigError, and its message starts with the file name and
// names a place: "fuzz.toml:<line>:<col>: ..." or "fuzz.toml: <key>: ..."; a loaded table has its
// documented ranges (spot checks below), one sample time for controller and plant, and loading the
// same text twice gives the same result.
#include <string>

#include "rt_app/param_table/param_table.hpp"
#include "tests/fuzz/fuzz_util.hpp"

using namespace svoc;
using svoc::fuzz::InRange;

namespace {

struct Loaded {
  control::ControllerParams cp;
  app::RtConfig rt;
  app::HilConfig hil;
  plant::PlantConfig pc;
};

Loaded Load(const std::string& text) {
  const app::ParameterTable t = app::ParseParameterTable(text, "fuzz.toml", {.rt = true, .hil = true});
  return Loaded{t.controller, t.rt, t.hil, t.plant};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Loaded l;
  try {
    l = Load(text);
  } catch (const config::ConfigError& e) {
    const std::string m = e.what();
    FUZZ_CHECK(svoc::fuzz::StartsWith(m, "fuzz.toml:") && m.size() > 12, "error names no place: \"%s\"", m.c_str());
    return 0;
  } catch (const std::exception& e) {
    FUZZ_CHECK(false, "not a ConfigError: %s", e.what());
  }
  FUZZ_CHECK(InRange(l.cp.ts_s, 1e-6, 1e-3) && InRange(l.cp.s_rated_va, 1.0, 1e6), "controller ranges");
  FUZZ_CHECK(l.rt.period_ns >= 10000 && l.rt.period_ns <= 10'000'000, "period_ns %lld",
             static_cast<long long>(l.rt.period_ns));
  FUZZ_CHECK(l.rt.clock == "lockstep" || l.rt.clock == "wallclock", "clock");
  FUZZ_CHECK(l.rt.cpus.size() <= 1024 && l.rt.io_cpus.size() <= 1024 && l.hil.plant_cpus.size() <= 1024,
             "CPU lists of %zu/%zu/%zu entries", l.rt.cpus.size(), l.rt.io_cpus.size(), l.hil.plant_cpus.size());
  for (const auto* v : {&l.rt.cpus, &l.rt.io_cpus, &l.hil.plant_cpus})
    for (int c : *v) FUZZ_CHECK(c >= 0 && c < 1024, "cpu %d", c);
  FUZZ_CHECK(l.hil.control_url != l.hil.ops_url, "urls");
  FUZZ_CHECK(InRange(l.pc.params.ts_s, 1e-6, 1e-3) && InRange(l.pc.params.vdc_half_v, 1.0, 2000.0), "plant ranges");
  FUZZ_CHECK(std::abs(l.pc.params.ts_s - l.cp.ts_s) <= 1e-9 * l.cp.ts_s, "plant ts_s %g != controller ts_s %g",
             l.pc.params.ts_s, l.cp.ts_s);
  FUZZ_CHECK(l.rt.log_queue_batches >= 16 && l.rt.log_queue_batches <= app::kMaxLogQueueBatches, "log_queue_batches %d",
             l.rt.log_queue_batches);
  const Loaded again = Load(text);
  FUZZ_CHECK(std::memcmp(&again.cp.ts_s, &l.cp.ts_s, sizeof(double)) == 0 && again.rt.cpus == l.rt.cpus &&
                 again.hil.ops_url == l.hil.ops_url && again.pc.params.lf_h == l.pc.params.lf_h,
             "not deterministic");
  return 0;
}
