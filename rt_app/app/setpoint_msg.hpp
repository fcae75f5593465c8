// svoc-rt's SVOC_SETPOINT handler logic apart from LCM (tested and fuzzed: tests/fuzz/fuzz_lcm_setpoint.cpp):
// the decoded setpoint_t becomes a PowerSetpoint that the RT thread hands to Controller::SetSetpoint,
// which validates it (finite, |S| per phase <= S_rated / 3) and changes nothing if it is rejected.
// A template over the message type, so fields added to setpoint_t need no change here.
#pragma once

#include "rt_app/control/setpoints.hpp"

namespace svoc::app {

template <class Msg>
control::PowerSetpoint SetpointFromLcm(const Msg& m) noexcept {
  control::PowerSetpoint sp;
  for (int x = 0; x < 3; ++x) {
    sp.p_w[x] = m.p_w[x];
    sp.q_var[x] = m.q_var[x];
  }
  return sp;
}

}  // namespace svoc::app
