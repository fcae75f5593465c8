#include "sim/scenario.hpp"

#include <algorithm>
#include <cmath>

#include "config/config_reader.hpp"

namespace svoc::sim {
namespace {

using config::TableReader;

constexpr double kPlausibleW = 1e5;  // plausibility only; the controller checks the rating

double ReadTime(TableReader& t, double duration) {
  return t.Number("t_s", 0.0, duration, "s (0 .. duration_s)");
}

}  // namespace

// A setpoint given either as totals (split equally) or per phase.
control::PowerSetpoint ReadSetpoint(TableReader& t) {
  const bool total = t.Has("p_total_w") || t.Has("q_total_var");
  const bool per_phase = t.Has("p_w") || t.Has("q_var");
  if (total && per_phase) {
    t.Fail("p_w", "give either p_total_w/q_total_var (split equally) or p_w/q_var per phase, not both");
  }
  if (!total && !per_phase) {
    t.Fail("p_total_w", "missing (expected p_total_w in W, or p_w = [a, b, c] in W)");
  }
  if (total) {
    return control::PowerSetpoint::Total(t.NumberOr("p_total_w", 0.0, -kPlausibleW, kPlausibleW, "W"),
                                         t.NumberOr("q_total_var", 0.0, -kPlausibleW, kPlausibleW, "var"));
  }
  control::PowerSetpoint sp;
  if (t.Has("p_w")) {
    const auto v = t.NumberArray("p_w", 3, -kPlausibleW, kPlausibleW, "W");
    std::copy(v.begin(), v.end(), sp.p_w.begin());
  }
  if (t.Has("q_var")) {
    const auto v = t.NumberArray("q_var", 3, -kPlausibleW, kPlausibleW, "var");
    std::copy(v.begin(), v.end(), sp.q_var.begin());
  }
  return sp;
}

bool ParsePhases(const std::string& s, std::array<bool, 3>* out) {
  std::array<bool, 3> p{false, false, false};
  if (s.empty() || s.size() > 3) return false;
  for (char c : s) {
    if (c < 'a' || c > 'c' || p[c - 'a']) return false;
    p[c - 'a'] = true;
  }
  *out = p;
  return true;
}

std::string PhasesName(const std::array<bool, 3>& p) {
  std::string s;
  for (int x = 0; x < 3; ++x)
    if (p[x]) s += static_cast<char>('a' + x);
  return s;
}

Scenario ParseScenario(const std::string& text, const std::string& name) {
  const toml::table root = config::ParseString(text, name);
  TableReader r(root, name);
  Scenario sc;
  sc.file = name;
  sc.name = r.String("name");
  sc.description = r.StringOr("description", "");
  sc.duration_s = r.Number("duration_s", 0.01, 3600.0, "s");
  sc.default_controller = r.StringOr("controller", "svoc", {"svoc", "svoc-noest", "baseline"});

  if (r.Has("load")) {
    TableReader l = r.Table("load");
    sc.load.override_config = true;
    sc.load.enabled = l.BoolOr("enabled", true);
    if (sc.load.enabled) {
      sc.load.r_ohm = l.Number("r_ohm", 5.0, 100.0, "ohm (Table II: 5-100)");
      sc.load.l_h = l.Number("l_h", 2e-3, 20e-3, "H (Table II: 2-20 mH)");
    }
    l.Finish();
  }

  TableReader init = r.Table("initial");
  sc.initial = ReadSetpoint(init);
  init.Finish();

  for (TableReader& t : r.TableArray("setpoint")) {
    SetpointEvent e;
    e.t_s = ReadTime(t, sc.duration_s);
    e.sp = ReadSetpoint(t);
    t.Finish();
    sc.setpoints.push_back(e);
  }

  for (TableReader& t : r.TableArray("grid")) {
    GridEvent e;
    e.t_s = ReadTime(t, sc.duration_s);
    const std::string ph = t.String("phases");
    if (!ParsePhases(ph, &e.phases)) {
      t.Fail("phases", "\"" + ph + "\" is not a phase set (expected one of a, b, c, ab, bc, ca, abc)");
    }
    e.clear = t.BoolOr("clear", false);
    if (t.Has("residual_pu")) e.residual_pu = t.Number("residual_pu", 0.0, 1.2, "pu");
    if (t.Has("residual_v")) {
      if (e.residual_pu) t.Fail("residual_v", "give residual_pu or residual_v, not both");
      e.residual_pu = t.Number("residual_v", 0.0, 60.0, "V rms (0 .. 1.2 pu of 50 V)") / 50.0;
    }
    if (t.Has("phase_jump_deg")) e.phase_jump_deg = t.Number("phase_jump_deg", -180.0, 180.0, "deg");
    if (t.Has("frequency_hz")) e.frequency_hz = t.Number("frequency_hz", 45.0, 55.0, "Hz");
    e.ramp_s = t.NumberOr("ramp_s", 0.0, 0.0, 60.0, "s");
    if (e.clear && (e.residual_pu || e.phase_jump_deg || e.frequency_hz)) {
      t.Fail("clear", "a clear event restores nominal; it cannot also set residual/phase/frequency");
    }
    if (!e.clear && !e.residual_pu && !e.phase_jump_deg && !e.frequency_hz) {
      t.Fail("phases", "the event changes nothing (give residual_pu, residual_v, phase_jump_deg, "
                       "frequency_hz or clear = true)");
    }
    e.label = t.StringOr("label", "");
    if (e.label.empty()) {
      e.label = e.clear ? "clear " + ph : ph;
      if (e.residual_pu) e.label += " to " + std::to_string(*e.residual_pu).substr(0, 4) + " pu";
      if (e.phase_jump_deg) e.label += " jump " + std::to_string(*e.phase_jump_deg).substr(0, 5) + " deg";
      if (e.frequency_hz) e.label += " f " + std::to_string(*e.frequency_hz).substr(0, 5) + " Hz";
    }
    t.Finish();
    sc.grid.push_back(e);
  }

  for (TableReader& t : r.TableArray("window")) {
    Window w;
    w.name = t.String("name");
    w.t0_s = t.Number("t0_s", 0.0, sc.duration_s, "s (0 .. duration_s)");
    w.t1_s = t.Number("t1_s", 0.0, sc.duration_s, "s (0 .. duration_s)");
    if (w.t1_s <= w.t0_s + 0.02) t.Fail("t1_s", "must be at least one cycle (20 ms) after t0_s");
    for (const Window& o : sc.windows)
      if (o.name == w.name) t.Fail("name", "window \"" + w.name + "\" is defined twice");
    t.Finish();
    sc.windows.push_back(w);
  }
  if (r.Has("acceptance")) {
    TableReader acc = r.Table("acceptance");
    sc.acceptance = ParseAcceptance(acc);
  }
  r.Finish();

  auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  std::stable_sort(sc.setpoints.begin(), sc.setpoints.end(), by_time);
  std::stable_sort(sc.grid.begin(), sc.grid.end(), by_time);
  ValidateAcceptance(sc, sc.acceptance);
  return sc;
}

Scenario LoadScenario(const std::string& path) {
  std::string text;
  {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw config::ConfigError(path + ": cannot open scenario file");
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
  }
  return ParseScenario(text, path);
}

}  // namespace svoc::sim
