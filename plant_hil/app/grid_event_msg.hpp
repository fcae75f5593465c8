// svoc-plant's SVOC_GRID_EVENT handler logic, apart from LCM so that it can be tested and fuzzed
// (tests/fuzz/fuzz_lcm_grid_event.cpp): validation of a decoded grid_event_t, and its conversion into
// a scenario [[grid]] event queued for the plant. Templates over the message type, so that fields added
// to grid_event_t (lcm_types/grid_event_t.lcm) need no change here.
// NOT real-time safe (allocates: the event label and the queue).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "plant_hil/app/plant_node.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::plant_app {

// error: 0 ok, 1 no phase selected, 2 a value out of range / not finite or an inconsistent event
// (the codes of grid_event_ack_t.error). field: the offending field, problem: why (both empty if ok).
struct GridEventCheck {
  std::int8_t error = 0;
  std::string field, problem;
  bool ok() const noexcept { return error == 0; }
  std::string Describe() const { return ok() ? "accepted" : field + ": " + problem; }
};

// The latest sample an event may name: 2^48 samples (445 years at 20 kHz). Far below 2^53, so that a
// queued event's sample survives the round trip through its time t_s = sample * Ts (double) exactly,
// which the time ordering of later events relies on (fuzz_lcm_grid_event found events near 2^56
// queued out of order).
inline constexpr std::int64_t kMaxGridEventSample = std::int64_t{1} << 48;

template <class Msg>
GridEventCheck CheckGridEvent(const Msg& e) {
  GridEventCheck c;
  auto fail = [&c](std::int8_t err, const char* field, std::string problem) {
    c.error = err;
    c.field = field;
    c.problem = std::move(problem);
    return c;
  };
  auto range = [](double v, double lo, double hi, const char* unit) {
    char b[160];
    std::snprintf(b, sizeof b, "%g is %s (allowed [%g, %g] %s)", v, std::isfinite(v) ? "out of range" : "not finite",
                  lo, hi, unit);
    return std::string(b);
  };
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (!e.phases[0] && !e.phases[1] && !e.phases[2]) return fail(1, "phases", "no phase selected");
  if (e.at_sample > kMaxGridEventSample) {
    return fail(2, "at_sample", std::to_string(e.at_sample) + " is out of range (allowed -1 (next sample) .. " +
                                    std::to_string(kMaxGridEventSample) + ")");
  }
  if (e.has_residual && !in(e.residual_pu, 0.0, 1.2)) return fail(2, "residual_pu", range(e.residual_pu, 0.0, 1.2, "pu"));
  if (e.has_phase_jump && !in(e.phase_jump_deg, -180.0, 180.0))
    return fail(2, "phase_jump_deg", range(e.phase_jump_deg, -180.0, 180.0, "deg"));
  if (e.has_frequency && !in(e.frequency_hz, 45.0, 55.0))
    return fail(2, "frequency_hz", range(e.frequency_hz, 45.0, 55.0, "Hz"));
  if (!in(e.ramp_s, 0.0, 60.0)) return fail(2, "ramp_s", range(e.ramp_s, 0.0, 60.0, "s"));
  if (e.clear && (e.has_residual || e.has_phase_jump || e.has_frequency))
    return fail(2, "clear", "a clear event cannot also set residual / phase jump / frequency");
  if (!e.clear && !e.has_residual && !e.has_phase_jump && !e.has_frequency)
    return fail(2, "clear", "the event changes nothing (no residual, phase jump, frequency or clear)");
  return c;
}

// What the handler does with a decoded grid_event_t: validates it and, if valid, appends it to
// `events->grid` at the first sample >= max(at_sample, next_free_sample, the last queued event's
// sample), counting it in *sum; a rejected event changes nothing but grid_events_rejected. Fills the
// answer's accepted / sample / t_s / error (utime and seq are the caller's).
template <class Msg, class Ack>
GridEventCheck ApplyGridEvent(const Msg& e, double ts_s, std::uint64_t next_free_sample, sim::Scenario* events,
                              PlantSummary* sum, Ack* ack) {
  GridEventCheck chk = CheckGridEvent(e);
  if (!chk.ok()) {
    ack->accepted = false;
    ack->sample = -1;
    ack->error = chk.error;
    ++sum->grid_events_rejected;
    return chk;
  }
  sim::GridEvent g;
  for (int x = 0; x < 3; ++x) g.phases[x] = e.phases[x] != 0;
  std::uint64_t at = e.at_sample < 0 ? next_free_sample : static_cast<std::uint64_t>(e.at_sample);
  if (at < next_free_sample) at = next_free_sample;  // the past cannot be changed; keep time order
  if (!events->grid.empty()) {
    const auto last = static_cast<std::uint64_t>(std::llround(events->grid.back().t_s / ts_s));
    if (at < last) at = last;
  }
  g.t_s = static_cast<double>(at) * ts_s;
  g.clear = e.clear != 0;
  if (e.has_residual) g.residual_pu = e.residual_pu;
  if (e.has_phase_jump) g.phase_jump_deg = e.phase_jump_deg;
  if (e.has_frequency) g.frequency_hz = e.frequency_hz;
  g.ramp_s = e.ramp_s;
  g.label = "lcm seq " + std::to_string(e.seq);
  events->grid.push_back(g);
  ack->accepted = true;
  ack->sample = static_cast<std::int64_t>(at);
  ack->t_s = g.t_s;
  ++sum->grid_events_applied;
  return chk;
}

}  // namespace svoc::plant_app
