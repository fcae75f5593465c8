// Loading the [plant] table of config/svoc.toml (library svoc_plant_config; start-up only,
// NOT real-time safe: allocates and throws svoc::config::ConfigError naming file:line, key, value
// and the allowed range).
#pragma once

#include "plant_hil/model/network_types.hpp"
#include "plant_hil/model/plant_types.hpp"
#include "rt_app/config/config_reader.hpp"

namespace svoc::plant {

struct PlantConfig {
  PlantParams params;         // the single-inverter plant (Plant)
  PlantSolverOptions solver;
  NetworkParams network;      // the N-branch plant (MicrogridPlant); one branch = params when the
                              // [[plant.inverter]] tables are absent
};

// Reads the physical keys (lf_h, rf_ohm, cf_f, lg_h, rg_ohm, cg_f, vdc_half_v, ts_s, grid_v_rms,
// grid_hz, load_a/load_b/load_c = {enabled, r_ohm, l_h}). Does not call Finish().
PlantParams LoadPlantParams(svoc::config::TableReader& plant);

// The N-branch description on top of the single-inverter keys already read into `base`; every
// table optional (config/svoc.toml documents each key):
//   [[plant.inverter]]  0..4 branches: rating_va (required), lf_h, rf_ohm, cf_f, vdc_half_v
//                       (default: the [plant] values), line_r_ohm, line_l_h (default 0: no line).
//                       None: one branch from [plant], rating 1000 VA.
//   [plant.bus]         c_f (default 0)
//   [plant.breaker]     closed (default true), interrupt = "current_zero" | "forced",
//                       cg_side = "grid" (default: Cg on the emulator's side) | "bus" (Cg counted
//                       in bus_c_f, grid.cg_f = 0: an open pole leaves Lg with no current at all)
//   [[plant.load]]      0..3 more load banks on the bus, load_a / load_b / load_c = {enabled, r_ohm,
//                       l_h} each optional (absent: that phase not connected); the [plant]
//                       load_a..load_c are the bus's first load bank.
// Cross-table checks (a line R needs an L; the bus keeps a capacitance with the breaker open) fail
// naming the key. Does not call Finish() on `plant`.
NetworkParams LoadNetworkParams(svoc::config::TableReader& plant, const PlantParams& base);

// LoadPlantParams, the solver keys (solver, arkode_step_s) and LoadNetworkParams, then Finish()
// (rejects unknown keys).
PlantConfig LoadPlantConfig(svoc::config::TableReader& plant);

}  // namespace svoc::plant
