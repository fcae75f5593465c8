// Loads the [controller] section of the parameter table (config/svoc.toml) into ControllerParams.
// Every key is required and range-checked; unknown keys are rejected. Errors: ConfigError naming the
// file, line, key, value and allowed range. NOT real-time safe (start-up only).
#pragma once

#include <string>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/control/params.hpp"

namespace svoc::config {

control::ControllerParams LoadControllerParams(TableReader& controller_table);
// Parses `path` and loads its [controller] table (other top-level tables are left to their owners).
control::ControllerParams LoadControllerParamsFromFile(const std::string& path);

}  // namespace svoc::config
