// The event model of svoc-fault: every command becomes a Plan, a time-ordered list of per-phase grid
// events with the semantics of a scenario's [[grid]] events (sim::GridEvent: residual pu, phase jump,
// frequency, ramp, clear), plus controller setpoints. Times are relative to the start of the plan
// (the --at offset is start_delay_s).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "rt_app/scenario/scenario.hpp"

namespace svoc::fault {

struct Plan {
  std::string name;                                // "sag a", "fig11_fault_a_0p1", ...
  double start_delay_s = 0.0;                      // --at
  double end_s = 0.0;                              // last event (or the scenario's duration)
  std::vector<sim::GridEvent> grid;                // time-sorted
  std::optional<PowerSetpoint> initial;   // scenario's [initial] / `setpoint`
  std::vector<sim::SetpointEvent> setpoints;       // time-sorted
};

struct SagArgs {
  std::array<bool, 3> phases{};
  std::optional<double> residual_pu;
  std::optional<double> jump_deg;
  std::optional<double> frequency_hz;
  double ramp_s = 0.0;
  std::optional<double> for_s;   // absent: until cleared
  double at_s = 0.0;
};

// A sag/fault: one event at t = 0 and, with --for, a clear of the same phases at t = for (same ramp).
// Throws InputError if the event changes nothing, or --for <= 0 or --for <= --ramp.
Plan MakeSagPlan(const SagArgs& a);
Plan MakeClearPlan(const std::array<bool, 3>& phases, double ramp_s, double at_s);
Plan MakeSetpointPlan(const PowerSetpoint& sp, double at_s);
// The scenario's events; phases left away from nominal at the end get a clear at duration_s.
Plan PlanFromScenario(const sim::Scenario& sc, double at_s);

// One line per event, e.g. "+0.500 s  a  residual 0.100 pu  ramp 0.010 s".
std::string DescribeEvent(const sim::GridEvent& e);
std::string DescribeSetpoint(const PowerSetpoint& sp);

}  // namespace svoc::fault
