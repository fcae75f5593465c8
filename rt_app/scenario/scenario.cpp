#include "rt_app/scenario/scenario.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "rt_app/common/names.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/output/output_set.hpp"

namespace svoc::sim {
namespace {

using config::TableReader;

constexpr double kPlausibleW = 1e5;  // plausibility only; the controller checks the rating

double ReadTime(TableReader& t, double duration) {
  return t.Number("t_s", 0.0, duration, "s (0 .. duration_s)");
}

}  // namespace

// A setpoint given either as totals (split equally) or per phase.
PowerSetpoint ReadSetpoint(TableReader& t) {
  const bool total = t.Has("p_total_w") || t.Has("q_total_var");
  const bool per_phase = t.Has("p_w") || t.Has("q_var");
  if (total && per_phase) {
    t.Fail("p_w", "give either p_total_w/q_total_var (split equally) or p_w/q_var per phase, not both");
  }
  if (!total && !per_phase) {
    t.Fail("p_total_w", "missing (expected p_total_w in W, or p_w = [a, b, c] in W)");
  }
  if (total) {
    return PowerSetpoint::Total(t.NumberOr("p_total_w", 0.0, -kPlausibleW, kPlausibleW, "W"),
                                         t.NumberOr("q_total_var", 0.0, -kPlausibleW, kPlausibleW, "var"));
  }
  PowerSetpoint sp;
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

bool IsSafeName(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength) return false;
  auto alnum = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); };
  if (!alnum(name[0])) return false;
  for (char c : name)
    if (!alnum(c) && c != '.' && c != '_' && c != '-') return false;
  return true;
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
  if (text.size() > kMaxScenarioBytes) {
    throw config::ConfigError(name + ": " + std::to_string(text.size()) + " bytes: over the limit of " +
                              std::to_string(kMaxScenarioBytes) + " bytes for a scenario file");
  }
  const toml::table root = config::ParseString(text, name);
  TableReader r(root, name);
  Scenario sc;
  sc.file = name;
  sc.name = r.String("name");
  if (!IsSafeName(sc.name)) {
    r.Fail("name", "\"" + out::Printable(sc.name) + "\" is not allowed: it names the output folder, so it must be 1.." +
                       std::to_string(kMaxNameLength) + " characters of A-Z a-z 0-9 . _ -, starting with a letter or digit");
  }
  sc.description = r.StringOr("description", "");
  sc.duration_s = r.Number("duration_s", 0.01, 3600.0, "s");
  sc.default_controller = r.StringOr("controller", "svoc", names::kControllers);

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
  sc.initial_where = init.Where("");
  init.Finish();

  std::vector<TableReader> setpoints = r.TableArray("setpoint"), grid = r.TableArray("grid");
  if (setpoints.size() + grid.size() > kMaxScenarioEvents) {
    r.Fail(grid.empty() ? "setpoint" : "grid", std::to_string(setpoints.size()) + " [[setpoint]] + " +
                                                   std::to_string(grid.size()) + " [[grid]] events: over the limit of " +
                                                   std::to_string(kMaxScenarioEvents) + " events");
  }
  for (TableReader& t : setpoints) {
    SetpointEvent e;
    e.where = t.Where("");
    e.t_s = ReadTime(t, sc.duration_s);
    e.sp = ReadSetpoint(t);
    t.Finish();
    sc.setpoints.push_back(e);
  }

  for (TableReader& t : grid) {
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

  std::vector<TableReader> windows = r.TableArray("window");
  if (windows.size() > kMaxScenarioWindows) {
    r.Fail("window", std::to_string(windows.size()) + " [[window]] tables: over the limit of " +
                         std::to_string(kMaxScenarioWindows));
  }
  for (TableReader& t : windows) {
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
  ParseMicrogrid(r, &sc);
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
    if (!f) throw config::ConfigError(path + ": cannot open scenario file: " + std::strerror(errno));
    char buf[4096];
    std::size_t n;
    // One byte past the limit is enough to refuse it (ParseScenario): a huge file is never read whole.
    while (text.size() <= kMaxScenarioBytes && (n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    const bool failed = std::ferror(f) != 0;
    std::fclose(f);
    if (failed) throw config::ConfigError(path + ": cannot read scenario file");
  }
  return ParseScenario(text, path);
}

void RefuseMicrogrid(const Scenario& sc, const std::string& program) {
  if (!sc.microgrid.present) return;
  throw config::ConfigError(sc.file + ": [microgrid]: a microgrid scenario (" + std::to_string(sc.microgrid.inverters.size()) +
                            " inverters, a grid breaker) runs in svoc-sim; " + program + " drives one inverter");
}

}  // namespace svoc::sim
