// The controller side of a scenario's playback: its setpoint events handed to the controller at the
// samples they are due (sample k is at t = k * Ts; an event at t_e takes effect at the first sample
// with t >= t_e), the same in every wiring. The plant side is plant_hil/playback/scenario_plant.hpp.
// NOT real-time safe where noted (messages allocate).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "rt_app/control/controller.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {

// Setpoint events -> the controller. Rejections are described in `messages` (allocates).
class SetpointPlayer {
 public:
  explicit SetpointPlayer(const Scenario& sc) : sc_(&sc) {}
  int Apply(double t_s, control::Controller& c, std::vector<std::string>* messages);

 private:
  const Scenario* sc_;
  std::size_t next_ = 0;
};

}  // namespace svoc::sim
