// Helpers of the microgrid tests: the shipped parameter table, and runs of the shipped microgrid
// scenarios (cached: each runs once per test binary).
#pragma once

#include <map>
#include <string>

#include "plant_hil/model/plant_config.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/config/controller_config.hpp"
#include "rt_app/scenario/scenario.hpp"
#include "rt_app/sim/microgrid_runner.hpp"

namespace svoc::test {

struct MicrogridConfig {
  control::ControllerParams cp;
  plant::PlantConfig pc;
};

inline const MicrogridConfig& ShippedConfig() {
  static const MicrogridConfig c = [] {
    const std::string path = std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml";
    const toml::table root = config::ParseFile(path);
    config::TableReader r(root, path);
    config::TableReader ct = r.Table("controller");
    config::TableReader pt = r.Table("plant");
    return MicrogridConfig{config::LoadControllerParams(ct), plant::LoadPlantConfig(pt)};
  }();
  return c;
}

struct MicrogridCase {
  sim::Scenario sc;
  sim::MicrogridRunResult r;
};

// scenarios/microgrid/NAME.toml with the S-VOC on the exact plant (ARKODE matches it within 1e-3,
// plant_hil/README.md), run once.
inline const MicrogridCase& RunShipped(const std::string& name) {
  static std::map<std::string, MicrogridCase> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  MicrogridCase c;
  c.sc = sim::LoadScenario(std::string(SVOC_SOURCE_DIR) + "/scenarios/microgrid/" + name + ".toml", ShippedConfig().cp);
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kExact;
  c.r = sim::RunMicrogrid(c.sc, ShippedConfig().cp, ShippedConfig().pc, opt);
  return cache.emplace(name, std::move(c)).first->second;
}

inline const sim::BusWindowMetrics& BusWindow(const sim::MicrogridRunResult& r, const std::string& name) {
  for (const auto& w : r.windows)
    if (w.name == name) return w;
  throw std::runtime_error("no bus window " + name);
}

}  // namespace svoc::test
