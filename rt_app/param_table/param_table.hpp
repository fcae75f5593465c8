// The parameter table (config/svoc.toml) loaded ONCE, the same way by every program that reads it
// (svoc-sim, svoc-rt, svoc-plant, svoc-board-emu, svoc-log-report): every table present is loaded and
// range-checked by its own loader (unknown keys rejected), and the checks that span tables are made
// at load, so no program accepts a file another one refuses:
//   * [plant] ts_s == [controller] ts_s (lock-step runs one plant step per controller sample; the
//     error names both places, file:line:col).
//   * [rt] period_ns == [controller] ts_s (the wall-clock loop runs one controller sample per period).
// [controller] and [plant] are always required; [rt], [hil], [security] when `needs` says so, and
// validated whenever present. Throws config::ConfigError. NOT real-time safe (start-up only).
#pragma once

#include <cstdint>
#include <string>

#include "plant_hil/model/plant_config.hpp"
#include "rt_app/control/params.hpp"
#include "rt_app/param_table/hil_config.hpp"
#include "rt_app/security/auth_config.hpp"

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
  SplitTableConfig split;             // defaults when [split] is absent
  bool has_rt = false, has_hil = false, has_security = false, has_split = false;
};

// [controller] ts_s as a wall-clock period, ns (rounded).
std::int64_t ExpectedPeriodNs(double ts_s);

ParameterTable LoadParameterTable(const std::string& path, TableNeeds needs = {});
ParameterTable ParseParameterTable(const std::string& text, const std::string& name, TableNeeds needs = {});

}  // namespace svoc::app
