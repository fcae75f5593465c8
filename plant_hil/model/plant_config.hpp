// Loading the [plant] table of config/svoc.toml (library svoc_plant_config; start-up only,
// NOT real-time safe: allocates and throws svoc::config::ConfigError naming file:line, key, value
// and the allowed range).
#pragma once

#include "config/config_reader.hpp"
#include "model/plant_types.hpp"

namespace svoc::plant {

struct PlantConfig {
  PlantParams params;
  PlantSolverOptions solver;
};

// Reads the physical keys (lf_h, rf_ohm, cf_f, lg_h, rg_ohm, cg_f, vdc_half_v, ts_s, grid_v_rms,
// grid_hz, load_a/load_b/load_c = {enabled, r_ohm, l_h}). Does not call Finish().
PlantParams LoadPlantParams(svoc::config::TableReader& plant);

// LoadPlantParams plus the solver keys (solver, arkode_step_s), then Finish() (rejects unknown keys).
PlantConfig LoadPlantConfig(svoc::config::TableReader& plant);

}  // namespace svoc::plant
