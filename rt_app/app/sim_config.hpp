// The parameter table as the offline programs (svoc-sim, svoc-envelope) read it: [controller] and
// [plant] loaded and range-checked, svoc-rt's / svoc-plant's tables accepted, anything else refused.
// The controller names the programs accept, from the one table (control::ControllerKindName), and
// the way they run their plotting scripts.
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

// Runs argv[0] (an absolute path) with the arguments and waits: true if it exited with status 0
// (the plotting scripts, with Debian's /usr/bin/python3).
bool RunProgram(const std::vector<std::string>& argv);

}  // namespace svoc::app
