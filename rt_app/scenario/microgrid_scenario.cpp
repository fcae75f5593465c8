// [microgrid], [[breaker]] and [[load_step]] of a scenario file (format: scenarios/README.md
// "Microgrid"). Everything is checked here, before anything runs; ranges are the N-branch plant's
// ([[plant.inverter]] of config/svoc.toml) and the bench's load bank (5-100 ohm, 2-20 mH).
#include <algorithm>
#include <string>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {
namespace {

using config::TableReader;

constexpr int kMaxInverters = 4;  // plant::kMaxBranches
constexpr int kMaxBanks = 4;      // plant::kMaxLoads

PhaseLoad ReadPhaseLoad(TableReader& t) {
  PhaseLoad l;
  l.enabled = t.BoolOr("enabled", true);
  if (l.enabled) {
    l.r_ohm = t.Number("r_ohm", 5.0, 100.0, "ohm (load bank: 5-100)");
    l.l_h = t.Number("l_h", 2e-3, 20e-3, "H (load bank: 2-20 mH)");
  }
  t.Finish();
  return l;
}

// load_a, load_b, load_c of a table, each optional.
std::array<std::optional<PhaseLoad>, 3> ReadBankPhases(TableReader& t) {
  std::array<std::optional<PhaseLoad>, 3> out;
  static const char* const kKeys[3] = {"load_a", "load_b", "load_c"};
  for (int x = 0; x < 3; ++x) {
    if (!t.Has(kKeys[x])) continue;
    TableReader l = t.Table(kKeys[x]);
    out[x] = ReadPhaseLoad(l);
  }
  return out;
}

MicrogridInverter ReadInverter(TableReader& t, double duration) {
  MicrogridInverter inv;
  inv.where = t.Where("");
  inv.rating_va = t.Number("rating_va", 10.0, 1e6, "VA");
  inv.line_r_ohm = t.NumberOr("line_r_ohm", 0.0, 0.0, 10.0, "ohm");
  inv.line_l_h = t.NumberOr("line_l_h", 0.0, 0.0, 0.1, "H");
  if (inv.line_r_ohm > 0.0 && inv.line_l_h <= 0.0) {
    t.Fail("line_l_h", "must be > 0 when line_r_ohm > 0 (a purely resistive line is not modelled)");
  }
  if (t.Has("ldc_r_ohm")) inv.ldc_r_ohm = t.Number("ldc_r_ohm", 0.0, 10.0, "ohm");
  if (t.Has("ldc_l_h")) inv.ldc_l_h = t.Number("ldc_l_h", 0.0, 0.1, "H");
  // Not given for an inverter behind a feeder: its compensation is commissioned to the feeder this
  // scenario describes (a lab measures it; a setting off by e leaves about e x the uncompensated
  // sharing error). Explicit values (0 = off) say otherwise.
  if (inv.line_l_h > 0.0) {
    if (!inv.ldc_r_ohm) inv.ldc_r_ohm = inv.line_r_ohm;
    if (!inv.ldc_l_h) inv.ldc_l_h = inv.line_l_h;
  }
  inv.start_s = t.NumberOr("start_s", 0.0, 0.0, duration, "s (0 .. duration_s)");
  if (t.Has("p_total_w") || t.Has("q_total_var") || t.Has("p_w") || t.Has("q_var")) inv.initial = ReadSetpoint(t);
  t.Finish();
  return inv;
}

BreakerEvent ReadBreaker(TableReader& t, double duration) {
  BreakerEvent e;
  e.where = t.Where("");
  e.t_s = t.Number("t_s", 0.0, duration, "s (0 .. duration_s)");
  const std::string a = t.String("action", {"open", "close", "reconnect"});
  e.action = a == "open" ? BreakerAction::kOpen : (a == "close" ? BreakerAction::kClose : BreakerAction::kReconnect);
  if (e.action == BreakerAction::kOpen) {
    e.forced = t.StringOr("interrupt", "current_zero", {"current_zero", "forced"}) == "forced";
  }
  if (e.action == BreakerAction::kReconnect) {
    e.resync = t.BoolOr("resync", true);
    e.timeout_s = t.NumberOr("timeout_s", 10.0, 0.02, 600.0, "s");
    e.expect_closed = t.StringOr("expect", "closed", {"closed", "refused"}) == "closed";
  }
  t.Finish();
  return e;
}

SyncCheckSpec ReadSyncCheck(TableReader& t) {
  SyncCheckSpec s;
  s.max_df_hz = t.NumberOr("max_df_hz", s.max_df_hz, 0.001, 5.0, "Hz");
  s.max_dphi_deg = t.NumberOr("max_dphi_deg", s.max_dphi_deg, 0.1, 90.0, "deg");
  s.max_dv_pct = t.NumberOr("max_dv_pct", s.max_dv_pct, 0.1, 50.0, "% of nominal");
  s.hold_s = t.NumberOr("hold_s", s.hold_s, 0.0, 10.0, "s");
  s.operator_timeout_s = t.NumberOr("operator_timeout_s", s.operator_timeout_s, 0.02, 600.0, "s");
  t.Finish();
  return s;
}

void ReadMicrogridTable(TableReader& m, MicrogridSpec* mg, double duration) {
  mg->present = true;
  mg->breaker_closed = m.BoolOr("breaker_closed", true);
  mg->bus_c_f = m.NumberOr("bus_c_f", 0.0, 0.0, 0.01, "F");
  std::vector<TableReader> invs = m.TableArray("inverter", false);
  if (invs.size() > static_cast<std::size_t>(kMaxInverters)) {
    m.Fail("inverter", std::to_string(invs.size()) + " [[microgrid.inverter]] tables: 1.." +
                           std::to_string(kMaxInverters) + " inverters");
  }
  bool all_lines = true;
  for (TableReader& t : invs) {
    mg->inverters.push_back(ReadInverter(t, duration));
    all_lines = all_lines && mg->inverters.back().line_l_h > 0.0;
  }
  if (all_lines && mg->bus_c_f <= 0.0) {
    m.Fail("bus_c_f", "must be > 0 when every inverter has a line (the bus needs a capacitance of its own "
                      "with the breaker open), got 0");
  }
  std::vector<TableReader> loads = m.TableArray("load");
  if (loads.size() > static_cast<std::size_t>(kMaxBanks - 1)) {
    m.Fail("load", std::to_string(loads.size()) + " [[microgrid.load]] tables: at most " +
                       std::to_string(kMaxBanks - 1) + " (banks 2..4; bank 1 is [load])");
  }
  for (TableReader& t : loads) {
    const auto ph = ReadBankPhases(t);
    t.Finish();
    BankLoad b{};
    for (int x = 0; x < 3; ++x)
      if (ph[x]) b[x] = *ph[x];
    mg->extra_loads.push_back(b);
  }
  if (m.Has("sync_check")) {
    TableReader s = m.Table("sync_check");
    mg->sync = ReadSyncCheck(s);
  }
  m.Finish();
}

}  // namespace

const char* BreakerActionName(BreakerAction a) {
  switch (a) {
    case BreakerAction::kOpen: return "open";
    case BreakerAction::kClose: return "close";
    case BreakerAction::kReconnect: return "reconnect";
  }
  return "?";
}

void ParseMicrogrid(TableReader& r, Scenario* sc) {
  MicrogridSpec& mg = sc->microgrid;
  if (r.Has("microgrid")) {
    TableReader m = r.Table("microgrid");
    ReadMicrogridTable(m, &mg, sc->duration_s);
  }
  std::vector<TableReader> br = r.TableArray("breaker"), ls = r.TableArray("load_step");
  if (!mg.present && (!br.empty() || !ls.empty())) {
    r.Fail(br.empty() ? "load_step" : "breaker", "needs a [microgrid] table (the N-branch plant has the breaker "
                                                  "and the load banks)");
  }
  const std::size_t n_events = sc->setpoints.size() + sc->grid.size() + br.size() + ls.size();
  if (n_events > kMaxScenarioEvents) {
    r.Fail(br.empty() ? "load_step" : "breaker", std::to_string(n_events) + " events ([[setpoint]] + [[grid]] + "
                       "[[breaker]] + [[load_step]]): over the limit of " + std::to_string(kMaxScenarioEvents));
  }
  for (TableReader& t : br) mg.breaker.push_back(ReadBreaker(t, sc->duration_s));
  const int n_banks = 1 + static_cast<int>(mg.extra_loads.size());
  for (TableReader& t : ls) {
    LoadStepEvent e;
    e.where = t.Where("");
    e.t_s = t.Number("t_s", 0.0, sc->duration_s, "s (0 .. duration_s)");
    e.bank = static_cast<int>(t.IntegerOr("bank", 1, 1, n_banks)) - 1;
    e.phase = ReadBankPhases(t);
    if (!e.phase[0] && !e.phase[1] && !e.phase[2]) {
      t.Fail("load_a", "the step changes nothing (give load_a, load_b and/or load_c)");
    }
    t.Finish();
    mg.load_steps.push_back(e);
  }
  auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  std::stable_sort(mg.breaker.begin(), mg.breaker.end(), by_time);
  std::stable_sort(mg.load_steps.begin(), mg.load_steps.end(), by_time);
}

}  // namespace svoc::sim
