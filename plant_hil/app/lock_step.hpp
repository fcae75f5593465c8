// The tail of one lock-step sample, shared by svoc-plant's single-inverter and microgrid nodes: once
// every command of sample k is in, step the plant, count the step and keep the RUNNING status going.
#pragma once

#include <cstdint>
#include <string>

#include "plant_hil/model/plant_types.hpp"
#include "rt_app/runtime/monotonic.hpp"

namespace svoc::plant_app {

// Steps the plant p (its sample k) with `in`, counts it in *steps and, every 256 steps, calls
// publish_running() when the wall clock has passed *next_status_ns (then 100 ms later again).
// Returns "" or, the step having failed, why (the node ends the run with it; nothing counted).
template <class Plant, class Inputs, class PublishRunning>
std::string StepLockStep(Plant& p, const Inputs& in, double ts_s, std::uint64_t* steps, std::int64_t* next_status_ns,
                         PublishRunning&& publish_running) {
  const std::uint64_t k = p.sample();
  const plant::StepStatus st = p.Step(in);
  if (st != plant::StepStatus::kOk) {
    return "t=" + std::to_string(static_cast<double>(k) * ts_s) + " s: plant step failed: " + plant::ToString(st);
  }
  ++*steps;
  if ((*steps & 255) == 0) {
    const std::int64_t now = rt::MonotonicNs();
    if (now >= *next_status_ns) {
      publish_running();
      *next_status_ns = now + 100'000'000;
    }
  }
  return {};
}

}  // namespace svoc::plant_app
