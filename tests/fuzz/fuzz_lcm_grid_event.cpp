// Fuzzes svoc-plant's SVOC_GRID_EVENT handler path (plant_hil/app/plant_node.cpp OnGridEvent):
// grid_event_t::decode, then plant_app::ApplyGridEvent (grid_event_msg.hpp: validation and queueing),
// with the handler's state (queued events, counters) kept across a sequence of messages (ForEachChunk).
// Invariants: the LCM codec round trip; an undecodable message is one decode error; a rejected event
// leaves the queue untouched, counts one rejection, answers accepted = false, sample -1, error 1 or 2,
// and names a field of the message; an accepted event is appended once, its values are in the
// documented ranges (residual [0, 1.2] pu, jump [-180, 180] deg, f [45, 55] Hz, ramp [0, 60] s), its
// answered sample is >= the requested one, >= next_free_sample and >= every queued event's sample
// (time order), and t_s = sample * Ts.
#include <string>

#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>

#include "plant_hil/app/grid_event_msg.hpp"
#include "tests/fuzz/lcm_fuzz.hpp"

using namespace svoc;
using svoc::fuzz::InRange;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr double kTs = 50e-6;
  sim::Scenario events;
  plant_app::PlantSummary sum;
  std::uint64_t next_free = 0, decode_errors = 0, calls = 0;
  std::int64_t last_sample = 0;
  svoc::fuzz::ForEachChunk(data, size, [&](const std::uint8_t* d, std::size_t n) {
    ++calls;
    svoc_lcm::grid_event_t e{};
    if (!svoc::fuzz::LcmDecodeChecked(d, n, &e)) {
      ++decode_errors;
      return;
    }
    svoc_lcm::grid_event_ack_t ack{};
    const std::size_t queued = events.grid.size();
    const plant_app::PlantSummary before = sum;
    const plant_app::GridEventCheck chk = plant_app::ApplyGridEvent(e, kTs, next_free, &events, &sum, &ack);
    if (!chk.ok()) {
      FUZZ_CHECK(events.grid.size() == queued, "a rejected event was queued");
      FUZZ_CHECK(sum.grid_events_rejected == before.grid_events_rejected + 1 &&
                     sum.grid_events_applied == before.grid_events_applied,
                 "rejection not counted once");
      FUZZ_CHECK(!ack.accepted && ack.sample == -1 && ack.error == chk.error && (chk.error == 1 || chk.error == 2),
                 "rejection answer: accepted %d sample %lld error %d", ack.accepted, static_cast<long long>(ack.sample),
                 ack.error);
      static const char* const kFields[] = {"phases", "at_sample", "residual_pu", "phase_jump_deg", "frequency_hz", "ramp_s", "clear"};
      bool named = false;
      for (const char* f : kFields) named = named || chk.field == f;
      FUZZ_CHECK(named && !chk.problem.empty(), "the rejection names no field: \"%s\"", chk.Describe().c_str());
      return;
    }
    FUZZ_CHECK(events.grid.size() == queued + 1, "an accepted event was not queued once");
    FUZZ_CHECK(sum.grid_events_applied == before.grid_events_applied + 1 &&
                   sum.grid_events_rejected == before.grid_events_rejected,
               "acceptance not counted once");
    const sim::GridEvent& g = events.grid.back();
    FUZZ_CHECK(g.phases[0] || g.phases[1] || g.phases[2], "no phase");
    FUZZ_CHECK(!g.residual_pu || InRange(*g.residual_pu, 0.0, 1.2), "residual");
    FUZZ_CHECK(!g.phase_jump_deg || InRange(*g.phase_jump_deg, -180.0, 180.0), "phase jump");
    FUZZ_CHECK(!g.frequency_hz || InRange(*g.frequency_hz, 45.0, 55.0), "frequency");
    FUZZ_CHECK(InRange(g.ramp_s, 0.0, 60.0), "ramp");
    FUZZ_CHECK(g.clear != (g.residual_pu || g.phase_jump_deg || g.frequency_hz), "clear and a change, or nothing");
    FUZZ_CHECK(ack.accepted && ack.error == 0, "accepted answer");
    FUZZ_CHECK(ack.sample >= 0, "accepted event answered with sample %lld", static_cast<long long>(ack.sample));
    FUZZ_CHECK(e.at_sample < 0 || ack.sample >= e.at_sample, "sample %lld before the requested %lld",
               static_cast<long long>(ack.sample), static_cast<long long>(e.at_sample));
    FUZZ_CHECK(static_cast<std::uint64_t>(ack.sample) >= next_free, "sample before next_free_sample");
    FUZZ_CHECK(ack.sample >= last_sample, "time order: sample %lld after %lld", static_cast<long long>(ack.sample),
               static_cast<long long>(last_sample));
    FUZZ_CHECK(ack.t_s == g.t_s && g.t_s == static_cast<double>(ack.sample) * kTs, "t_s");
    last_sample = ack.sample;
    // The plant moves on: later events cannot be placed before the samples already run.
    next_free += static_cast<std::uint64_t>(e.seq & 0xFF);
  });
  FUZZ_CHECK(sum.grid_events_applied + sum.grid_events_rejected + decode_errors == calls, "every message counted");
  return 0;
}
