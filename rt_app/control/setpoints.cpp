#include "rt_app/control/setpoints.hpp"

#include <algorithm>
#include <cmath>

namespace svoc::control {

void SetpointRamp::Step() noexcept {
  for (int x = 0; x < 3; ++x) {
    applied_.p_w[x] += std::clamp(target_.p_w[x] - applied_.p_w[x], -step_, step_);
    applied_.q_var[x] += std::clamp(target_.q_var[x] - applied_.q_var[x], -step_, step_);
  }
}

}  // namespace svoc::control
