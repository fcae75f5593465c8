// The parameter table (config/svoc.toml) loaded ONCE, the same way by every program that reads it
// (svoc-sim, svoc-rt, svoc-plant, svoc-board-emu, svoc-log-report): every table present is loaded and
// range-checked by its own loader (unknown keys rejected), and the checks that span tables are made
// at load, so no program accepts a file another one refuses:
//   * [plant] ts_s == [controller] ts_s (lock-step runs one plant step per controller sample; the
//     error names both places, file:line:col).
// [controller] and [plant] are always required; [rt], [hil], [security] when `needs` says so, and
// validated whenever present. Throws config::ConfigError. NOT real-time safe (start-up only).
#pragma once

#include <string>

#include "app/hil_config.hpp"
#include "control/params.hpp"
#include "model/plant_config.hpp"
#include "security/auth_config.hpp"

namespace svoc::app {

struct TableNeeds {
  bool rt = false, hil = false, security = false;
};

struct ParameterTable {
  std::string file;
  control::ControllerParams controller;
  plant::PlantConfig plant;
  RtConfig rt;                        // defaults (hil_config.hpp) when the table is absent
  HilConfig hil;
  security::SecurityConfig security;
  bool has_rt = false, has_hil = false, has_security = false;
};

ParameterTable LoadParameterTable(const std::string& path, TableNeeds needs = {});
ParameterTable ParseParameterTable(const std::string& text, const std::string& name, TableNeeds needs = {});

}  // namespace svoc::app
