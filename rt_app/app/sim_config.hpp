// The parameter table as the offline programs (svoc-sim, svoc-envelope) read it: [controller] and
// [plant] loaded and range-checked, svoc-rt's / svoc-plant's tables accepted, anything else refused.
// And the controller names the programs accept, from the one table (control::ControllerKindName).
// NOT real-time safe (start-up only).
#pragma once

#include <string>
#include <vector>

#include "control/params.hpp"
#include "model/plant_config.hpp"

namespace svoc::app {

struct SimConfig {
  control::ControllerParams cp;
  plant::PlantConfig pc;
};

// Throws config::ConfigError (file, line, key, value, allowed range).
SimConfig LoadSimConfig(const std::string& path);

// "svoc", "svoc-noest", "baseline": every control::ControllerKind by its name.
std::vector<std::string> ControllerNames();

}  // namespace svoc::app
