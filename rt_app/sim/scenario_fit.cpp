// The scenario checks that need the controller's parameters (declared in sim/scenario.hpp): kept out
// of the scenario model's own library so the model has no controller dependency; the rule itself is
// the controller's (control::ValidateSetpoint, header-only).
#include <string>

#include "config/config_reader.hpp"
#include "control/params.hpp"
#include "control/setpoints.hpp"
#include "sim/scenario.hpp"

namespace svoc::sim {

void CheckScenarioFits(const Scenario& sc, const control::ControllerParams& cp) {
  auto check = [&](const PowerSetpoint& sp, const std::string& where, const std::string& what) {
    const control::SetpointCheck c = control::ValidateSetpoint(sp, cp.s_rated_va);
    if (!c.ok()) {
      throw config::ConfigError(where + ": " + what + ": " + control::Describe(c) +
                                " (controller.s_rated_va = " + std::to_string(cp.s_rated_va) + " VA)");
    }
  };
  check(sc.initial, sc.initial_where, "initial");
  for (std::size_t i = 0; i < sc.setpoints.size(); ++i) {
    check(sc.setpoints[i].sp, sc.setpoints[i].where, "setpoint at t_s = " + std::to_string(sc.setpoints[i].t_s));
  }
}

Scenario LoadScenario(const std::string& path, const control::ControllerParams& cp) {
  Scenario sc = LoadScenario(path);
  CheckScenarioFits(sc, cp);
  return sc;
}

}  // namespace svoc::sim
