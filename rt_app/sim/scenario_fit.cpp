// The scenario checks that need the controller's parameters (declared in scenario/scenario.hpp): kept out
// of the scenario model's own library so the model has no controller dependency; the rule itself is
// the controller's (control::ValidateSetpoint, header-only).
#include <string>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/control/params.hpp"
#include "rt_app/control/setpoints.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {

void CheckScenarioFits(const Scenario& sc, const control::ControllerParams& cp) {
  auto check = [&](const PowerSetpoint& sp, double s_rated, const std::string& rating_key, const std::string& where,
                   const std::string& what) {
    const control::SetpointCheck c = control::ValidateSetpoint(sp, s_rated);
    if (!c.ok()) {
      throw config::ConfigError(where + ": " + what + ": " + control::Describe(c) + " (" + rating_key + " = " +
                                std::to_string(s_rated) + " VA)");
    }
  };
  if (!sc.microgrid.present) {
    check(sc.initial, cp.s_rated_va, "controller.s_rated_va", sc.initial_where, "initial");
    for (std::size_t i = 0; i < sc.setpoints.size(); ++i) {
      check(sc.setpoints[i].sp, cp.s_rated_va, "controller.s_rated_va", sc.setpoints[i].where,
            "setpoint at t_s = " + std::to_string(sc.setpoints[i].t_s));
    }
    return;
  }
  // A microgrid: every inverter's own setpoint, and every [[setpoint]] (given to each), against its rating.
  for (std::size_t k = 0; k < sc.microgrid.inverters.size(); ++k) {
    const MicrogridInverter& inv = sc.microgrid.inverters[k];
    const std::string key = "microgrid.inverter[" + std::to_string(k) + "].rating_va";
    if (inv.initial) {
      check(*inv.initial, inv.rating_va, key, inv.where, "inverter " + std::to_string(k + 1));
    } else {
      check(sc.initial, inv.rating_va, key, sc.initial_where, "initial, for inverter " + std::to_string(k + 1));
    }
    for (const SetpointEvent& e : sc.setpoints) {
      check(e.sp, inv.rating_va, key, e.where,
            "setpoint at t_s = " + std::to_string(e.t_s) + ", for inverter " + std::to_string(k + 1));
    }
  }
}

Scenario LoadScenario(const std::string& path, const control::ControllerParams& cp) {
  Scenario sc = LoadScenario(path);
  CheckScenarioFits(sc, cp);
  return sc;
}

}  // namespace svoc::sim
