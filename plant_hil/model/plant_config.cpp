#include "model/plant_config.hpp"

#include <cmath>

namespace svoc::plant {

PlantParams LoadPlantParams(svoc::config::TableReader& r) {
  PlantParams p;
  p.lf_h = r.Number("lf_h", 1e-5, 1.0, "H");
  p.rf_ohm = r.Number("rf_ohm", 0.0, 10.0, "ohm");
  p.cf_f = r.Number("cf_f", 1e-7, 1e-2, "F");
  p.lg_h = r.Number("lg_h", 1e-5, 1.0, "H");
  p.rg_ohm = r.Number("rg_ohm", 0.0, 10.0, "ohm");
  p.cg_f = r.Number("cg_f", 0.0, 1e-2, "F");
  p.vdc_half_v = r.Number("vdc_half_v", 1.0, 2000.0, "V");
  p.ts_s = r.Number("ts_s", 1e-6, 1e-3, "s");
  p.grid_v_rms = r.Number("grid_v_rms", 1.0, 1000.0, "V");
  p.grid_hz = r.Number("grid_hz", 10.0, 400.0, "Hz");
  constexpr const char* kLoadKeys[kPhases] = {"load_a", "load_b", "load_c"};
  for (int ph = 0; ph < kPhases; ++ph) {
    svoc::config::TableReader l = r.Table(kLoadKeys[ph]);
    LoadParams& lp = p.load[ph];
    lp.enabled = l.Bool("enabled");
    // The bench's load bank (paper Table II): 5-100 ohm in series with 2-20 mH per phase.
    lp.r_ohm = l.Number("r_ohm", 5.0, 100.0, "ohm");
    lp.l_h = l.Number("l_h", 2e-3, 20e-3, "H");
    l.Finish();
  }
  return p;
}

PlantConfig LoadPlantConfig(svoc::config::TableReader& r) {
  PlantConfig c;
  c.params = LoadPlantParams(r);
  const std::string solver = r.String("solver", {"arkode", "exact"});
  c.solver.kind = solver == "exact" ? PlantSolverKind::kExact : PlantSolverKind::kArkode;
  c.solver.arkode_step_s = r.Number("arkode_step_s", 1e-7, c.params.ts_s, "s");
  const double n = c.params.ts_s / c.solver.arkode_step_s;
  if (std::abs(n - std::round(n)) > 1e-6 * n) {
    r.Fail("arkode_step_s", "must divide ts_s = " + std::to_string(c.params.ts_s) +
                                " s into a whole number of steps");
  }
  r.Finish();
  return c;
}

}  // namespace svoc::plant
