// The pieces both in-process lock-step runners (runner.cpp: one inverter; microgrid_runner.cpp: N)
// end each sample and each run with, for their result types (steps, completed, messages, wall_s,
// realtime_factor).
#pragma once

#include <chrono>
#include <string>

#include "plant_hil/model/plant_types.hpp"

namespace svoc::sim {

// Steps the plant with `in`; a failed step ends the run (false) with its reason at time t.
template <class Plant, class Inputs, class Result>
bool StepPlantOrStop(Plant& plant, const Inputs& in, double t, Result* res) {
  const plant::StepStatus st = plant.Step(in);
  if (st != plant::StepStatus::kOk) {
    res->completed = false;
    res->messages.push_back("t=" + std::to_string(t) + " s: plant step failed: " + plant::ToString(st));
    return false;
  }
  ++res->steps;
  return true;
}

// The loop's wall time and simulated seconds per wall second.
template <class Result>
void RecordWallTime(std::chrono::steady_clock::time_point wall0, double ts_s, Result* res) {
  res->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res->realtime_factor = res->wall_s > 0 ? static_cast<double>(res->steps) * ts_s / res->wall_s : 0.0;
}

}  // namespace svoc::sim
