#include "rt_app/sim/setpoint_player.hpp"

namespace svoc::sim {

int SetpointPlayer::Apply(double t, control::Controller& c, std::vector<std::string>* messages) {
  int n = 0;
  while (next_ < sc_->setpoints.size() && sc_->setpoints[next_].t_s <= t + 1e-12) {
    const auto chk = c.SetSetpoint(sc_->setpoints[next_++].sp);
    if (!chk.ok() && messages) messages->push_back("t=" + std::to_string(t) + " s: " + control::Describe(chk));
    ++n;
  }
  return n;
}

}  // namespace svoc::sim
