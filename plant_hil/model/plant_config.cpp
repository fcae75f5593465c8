#include "plant_hil/model/plant_config.hpp"

#include <cmath>
#include <stdexcept>

#include "plant_hil/model/network_model.hpp"
#include "rt_app/common/names.hpp"

namespace svoc::plant {

static_assert(static_cast<int>(PlantSolverKind::kArkode) == 0 && static_cast<int>(PlantSolverKind::kExact) == 1,
              "rt_app/common/names.hpp kSolvers lists every PlantSolverKind in its order");

namespace {
constexpr const char* kLoadKeys[kPhases] = {"load_a", "load_b", "load_c"};

LoadParams ReadLoad(svoc::config::TableReader& l) {
  LoadParams lp;
  lp.enabled = l.Bool("enabled");
  // The bench's load bank (paper Table II): 5-100 ohm in series with 2-20 mH per phase.
  lp.r_ohm = l.Number("r_ohm", 5.0, 100.0, "ohm");
  lp.l_h = l.Number("l_h", 2e-3, 20e-3, "H");
  l.Finish();
  return lp;
}

BranchParams ReadBranch(svoc::config::TableReader& t, const PlantParams& base) {
  BranchParams b;
  b.rating_va = t.Number("rating_va", 10.0, 1e6, "VA");
  b.lf_h = t.NumberOr("lf_h", base.lf_h, 1e-5, 1.0, "H");
  b.rf_ohm = t.NumberOr("rf_ohm", base.rf_ohm, 0.0, 10.0, "ohm");
  b.cf_f = t.NumberOr("cf_f", base.cf_f, 0.0, 1e-2, "F");
  b.vdc_half_v = t.NumberOr("vdc_half_v", base.vdc_half_v, 1.0, 2000.0, "V");
  b.line_r_ohm = t.NumberOr("line_r_ohm", 0.0, 0.0, 10.0, "ohm");
  b.line_l_h = t.NumberOr("line_l_h", 0.0, 0.0, 0.1, "H");
  if (b.line_r_ohm > 0.0 && b.line_l_h == 0.0) {
    t.Fail("line_l_h", "must be > 0 when line_r_ohm > 0 (a purely resistive line is not modelled)");
  }
  if (b.has_line() && b.cf_f == 0.0) t.Fail("cf_f", "must be > 0 behind a line impedance");
  t.Finish();
  return b;
}

void ReadBranches(svoc::config::TableReader& r, NetworkParams* n) {
  std::vector<svoc::config::TableReader> inv = r.TableArray("inverter");
  if (inv.empty()) return;  // keep the single branch from [plant]
  if (inv.size() > static_cast<std::size_t>(kMaxBranches)) {
    r.Fail("inverter", std::to_string(inv.size()) + " [[plant.inverter]] tables: at most 4 branches");
  }
  n->n_branches = static_cast<int>(inv.size());
  const PlantParams base = [&] {
    PlantParams b;
    b.lf_h = n->branch[0].lf_h;
    b.rf_ohm = n->branch[0].rf_ohm;
    b.cf_f = n->branch[0].cf_f;
    b.vdc_half_v = n->branch[0].vdc_half_v;
    return b;
  }();
  for (std::size_t k = 0; k < inv.size(); ++k) n->branch[k] = ReadBranch(inv[k], base);
}

void ReadExtraLoads(svoc::config::TableReader& r, NetworkParams* n) {
  std::vector<svoc::config::TableReader> loads = r.TableArray("load");
  if (loads.size() > static_cast<std::size_t>(kMaxLoads - 1)) {
    r.Fail("load", std::to_string(loads.size()) +
                       " [[plant.load]] tables: at most 3 (load_a..load_c of [plant] is the first bank)");
  }
  for (svoc::config::TableReader& t : loads) {
    BusLoadParams& l = n->load[n->n_loads++];
    bool any = false;
    for (int ph = 0; ph < kPhases; ++ph) {
      l.phase[ph].enabled = false;  // not connected
      if (!t.Has(kLoadKeys[ph])) continue;
      svoc::config::TableReader lt = t.Table(kLoadKeys[ph]);
      l.phase[ph] = ReadLoad(lt);
      any = true;
    }
    if (!any) t.Fail("load_a", "missing: a [[plant.load]] connects at least one of load_a, load_b, load_c");
    t.Finish();
  }
}
}  // namespace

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
  for (int ph = 0; ph < kPhases; ++ph) {
    svoc::config::TableReader l = r.Table(kLoadKeys[ph]);
    p.load[ph] = ReadLoad(l);
  }
  return p;
}

NetworkParams LoadNetworkParams(svoc::config::TableReader& r, const PlantParams& base) {
  NetworkParams n = NetworkFromPlant(base);
  ReadBranches(r, &n);
  if (r.Has("bus")) {
    svoc::config::TableReader b = r.Table("bus");
    n.bus_c_f = b.NumberOr("c_f", 0.0, 0.0, 1e-2, "F");
    b.Finish();
  }
  if (r.Has("breaker")) {
    svoc::config::TableReader b = r.Table("breaker");
    n.breaker_closed = b.BoolOr("closed", true);
    const std::string how = b.StringOr("interrupt", "current_zero", {"current_zero", "forced"});
    n.breaker_interrupt = how == "forced" ? Interrupt::kForced : Interrupt::kAtCurrentZero;
    if (b.StringOr("cg_side", "grid", {"grid", "bus"}) == "bus") {
      n.bus_c_f += n.grid.cg_f;  // the emulator's Cg on the bus side: it leaves with the bus
      n.grid.cg_f = 0.0;
    }
    b.Finish();
  }
  ReadExtraLoads(r, &n);
  double c_open = n.bus_c_f;
  for (int k = 0; k < n.n_branches; ++k) c_open += n.branch[k].has_line() ? 0.0 : n.branch[k].cf_f;
  if (!(c_open > 0.0)) {
    r.Fail(r.Has("bus") ? "bus" : "inverter",
           "the bus has no capacitance of its own with the breaker open (every inverter is behind a "
           "line impedance, or has cf_f = 0): set [plant.bus] c_f > 0");
  }
  try {
    CheckNetworkParams(n);
  } catch (const std::invalid_argument& e) {
    r.Fail("inverter", e.what());  // not reachable through the ranges above; kept as a net
  }
  return n;
}

PlantConfig LoadPlantConfig(svoc::config::TableReader& r) {
  PlantConfig c;
  c.params = LoadPlantParams(r);
  const std::string solver = r.String("solver", names::kSolvers);
  c.solver.kind = static_cast<PlantSolverKind>(names::IndexOf(names::kSolvers, solver));
  c.solver.arkode_step_s = r.Number("arkode_step_s", 1e-7, c.params.ts_s, "s");
  const double n = c.params.ts_s / c.solver.arkode_step_s;
  if (std::abs(n - std::round(n)) > 1e-6 * n) {
    r.Fail("arkode_step_s", "must divide ts_s = " + std::to_string(c.params.ts_s) +
                                " s into a whole number of steps");
  }
  c.network = LoadNetworkParams(r, c.params);
  r.Finish();
  return c;
}

}  // namespace svoc::plant
