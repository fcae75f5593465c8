// The controller of one inverter of a microgrid scenario: the configured controller scaled to that
// inverter's rating, with the scenario's own line-drop compensation settings. One function for every
// program that builds inverter k's controller (svoc-sim's in-process run, svoc-rt --inverter k,
// svoc-log-report --inverter k), so the HIL stays the in-process run. Parameters only: it needs the
// controller's parameter types (rt_app/control/params.hpp), not the controller.
// Start-up only; NOT real-time safe.
#pragma once

#include "rt_app/control/params.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {

// The controller of an inverter of `rating_va`: the configured controller in per unit of its rating
// (S_rated, the oscillator's droops, the current limit, the overcurrent trip and the setpoint ramp
// scale with rating / controller.s_rated_va; the loop gains, which act on physical volts and amps
// through the same LC filter, do not).
control::ControllerParams ControllerForRating(const control::ControllerParams& cp, double rating_va);
// The controller of a scenario's inverter: ControllerForRating of its rating, with its own line-drop
// compensation settings (ldc_r_ohm, ldc_l_h) where the scenario gives them.
control::ControllerParams ControllerForInverter(const control::ControllerParams& cp, const MicrogridInverter& inv);

}  // namespace svoc::sim
