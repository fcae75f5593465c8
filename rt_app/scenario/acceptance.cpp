#include "rt_app/scenario/acceptance.hpp"

#include <algorithm>
#include <cmath>

#include "rt_app/common/names.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {
namespace {

using config::TableReader;

constexpr double kBig = 1e5;

struct CheckInfo {
  CheckKind kind;
  const char* name;
};
constexpr CheckInfo kChecks[] = {
    {CheckKind::kPBand, "p_band"},         {CheckKind::kQBand, "q_band"},
    {CheckKind::kIRmsMax, "i_rms_max"},    {CheckKind::kIPeakMax, "i_peak_max"},
    {CheckKind::kRecovery, "recovery"},    {CheckKind::kFBand, "f_band"},
    {CheckKind::kSync, "sync"},            {CheckKind::kPVariation, "p_variation"},
    {CheckKind::kRating, "rating"},        {CheckKind::kQChange, "q_change"},
    {CheckKind::kPChange, "p_change"},     {CheckKind::kQMean, "q_mean"},
    {CheckKind::kPDeviation, "p_deviation"}, {CheckKind::kPLoss, "p_loss"},
    {CheckKind::kOvershoot, "overshoot"},  {CheckKind::kTrip, "trip"},
};

struct AnchorInfo {
  Anchor anchor;
  const char* name;
};
constexpr AnchorInfo kAnchors[] = {{Anchor::kRun, "run"},         {Anchor::kPre, "pre"},
                                   {Anchor::kFault, "fault"},     {Anchor::kClear, "clear"},
                                   {Anchor::kSetpoint, "setpoint"}, {Anchor::kFrequency, "frequency"}};

bool ValidName(const std::string& s) {
  if (s.empty() || s.size() > 48) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

// Exactly one of two keys; returns true if the first was given.
bool OneOf(TableReader& t, const char* a, const char* b) {
  const bool ha = t.Has(a), hb = t.Has(b);
  if (ha == hb) t.Fail(a, std::string(ha ? "give " : "missing: give ") + a + " or " + b + (ha ? ", not both" : ""));
  return ha;
}

// limit_a (A), or the limit scaled from the limiter's Imax.
void ReadCurrentLimit(TableReader& t, const char* scaled_key, const char* unit, LimitScale scale, Criterion& c) {
  if (OneOf(t, "limit_a", scaled_key)) {
    c.limit = t.Number("limit_a", 1e-6, 1000.0, "A");
  } else {
    c.limit = t.Number(scaled_key, 1e-6, 100.0, unit);
    c.scale = scale;
  }
}

void ReadLimit(TableReader& t, Criterion& c) {
  switch (c.check) {
    case CheckKind::kPBand:
      c.relative = OneOf(t, "band_pct", "band_w");
      c.limit = c.relative ? t.Number("band_pct", 1e-6, 1000.0, "% of |P*|") : t.Number("band_w", 1e-6, kBig, "W");
      if (t.Has("ref_w")) c.ref_value = t.Number("ref_w", -kBig, kBig, "W");
      break;
    case CheckKind::kQBand:
      c.limit = t.Number("band_var", 1e-6, kBig, "var");
      if (t.Has("ref_var")) c.ref_value = t.Number("ref_var", -kBig, kBig, "var");
      if (t.Has("v_within_pct")) c.v_within_pct = t.Number("v_within_pct", 1e-6, 100.0, "% of the nominal voltage");
      break;
    case CheckKind::kIRmsMax: ReadCurrentLimit(t, "limit_imax", "x Imax", LimitScale::kImax, c); break;
    case CheckKind::kIPeakMax: ReadCurrentLimit(t, "limit_imax_peak", "x sqrt2 Imax", LimitScale::kImaxPeak, c); break;
    case CheckKind::kRecovery:
      c.limit = t.Number("max_s", 1e-6, 3600.0, "s");
      c.band_pct = t.NumberOr("band_pct", 5.0, 1e-6, 100.0, "% of |P*|");
      break;
    case CheckKind::kFBand: c.limit = t.Number("max_dev_hz", 1e-6, 10.0, "Hz"); break;
    case CheckKind::kSync: c.limit = t.Number("max_hz", 1e-6, 10.0, "Hz"); break;
    case CheckKind::kPVariation: c.limit = t.Number("max_w", 1e-6, kBig, "W"); break;
    case CheckKind::kRating: c.limit = t.Number("margin_pct", 0.0, 100.0, "% above S_rated/3"); break;
    case CheckKind::kQChange:
      c.reference = t.String("reference");
      c.at_least = OneOf(t, "min_var", "max_abs_var");
      c.limit = c.at_least ? t.Number("min_var", -kBig, kBig, "var") : t.Number("max_abs_var", 1e-6, kBig, "var");
      break;
    case CheckKind::kPChange:
      c.reference = t.String("reference");
      c.limit = t.Number("max_abs_pct", 1e-6, 1000.0, "% of the reference mean");
      break;
    case CheckKind::kQMean: c.limit = t.Number("min_var", -kBig, kBig, "var"); break;
    case CheckKind::kPDeviation: c.limit = t.Number("min_pct", 1e-6, 1000.0, "% of |P*|"); break;
    case CheckKind::kPLoss: c.limit = t.Number("min_pct", 1e-6, 100.0, "% of the phases' P*"); break;
    case CheckKind::kOvershoot: c.limit = t.Number("max_pct", 0.0, 1000.0, "% of the step"); break;
    case CheckKind::kTrip: {
      const std::string e = t.StringOr("expect", "none");
      const std::vector<std::string> names = TripCauseNames();
      if (e != "none" && std::find(names.begin(), names.end(), e) == names.end()) {
        std::string allowed = "\"none\"";
        for (const auto& n : names) allowed += ", \"" + n + "\"";
        t.Fail("expect", "\"" + e + "\" is not a trip cause (expected one of " + allowed + ")");
      }
      c.expect = e;
      break;
    }
  }
}

void ReadWhere(TableReader& t, Criterion& c) {
  if (t.Has("window") && t.Has("during")) t.Fail("during", "give window (a [[window]] name) or during, not both");
  if (t.Has("window")) {
    c.anchor = Anchor::kWindow;
    c.window = t.String("window");
    for (const char* k : {"from_s", "to_s", "until"})
      if (t.Has(k)) t.Fail(k, "only with during = ... (a named window has its own t0_s, t1_s)");
    return;
  }
  if (!t.Has("during")) {
    if (c.check != CheckKind::kTrip) {
      t.Fail("during", "missing (expected window = \"NAME\" or during = \"run\" | \"pre\" | \"fault\" | \"clear\" | "
                       "\"setpoint\" | \"frequency\")");
    }
    c.anchor = Anchor::kRun;
    return;
  }
  const std::string d = t.String("during", {"run", "pre", "fault", "clear", "setpoint", "frequency"});
  for (const auto& a : kAnchors)
    if (d == a.name) c.anchor = a.anchor;
  c.from_s = t.NumberOr("from_s", 0.0, -60.0, 3600.0, "s after the anchor");
  c.to_s = t.NumberOr("to_s", 0.0, -3600.0, 60.0, "s after the window's end event");
  if (t.Has("until")) {
    if (c.anchor != Anchor::kFault) t.Fail("until", "only with during = \"fault\"");
    c.until_next = t.String("until", {"clear", "next"}) == "next";
  }
}

void ReadApplicability(TableReader& t, Criterion& c, const AcceptanceOptions& opt) {
  const std::string ph = t.StringOr("phases", "abc");
  if (ph == "faulty") {
    c.phase_select = PhaseSelect::kFaulty;
  } else if (ph == "healthy") {
    c.phase_select = PhaseSelect::kHealthy;
  } else if (!ParsePhases(ph, &c.phases)) {
    t.Fail("phases", "\"" + ph + "\" is not a phase set (expected a, b, c, ab, bc, ca, abc, faulty or healthy)");
  }
  if (t.Has("statistic")) {
    if (c.check != CheckKind::kPBand && c.check != CheckKind::kQBand) t.Fail("statistic", "only for p_band and q_band");
    c.statistic = t.String("statistic", {"each_cycle", "mean"}) == "mean" ? Statistic::kMean : Statistic::kEachCycle;
  }
  if (t.Has("controllers")) c.controllers = t.StringArray("controllers", 1, names::kControllers);
  if (t.Has("families")) {
    if (!opt.allow_families) t.Fail("families", "only in test matrix files (a scenario is one case)");
    c.families = t.StringArray("families", 1);
  }
  if (t.Has("jump_below_deg")) c.jump_below_deg = t.Number("jump_below_deg", 0.0, 360.0, "deg");
  if (t.Has("jump_at_least_deg")) c.jump_at_least_deg = t.Number("jump_at_least_deg", 0.0, 360.0, "deg");
  c.report_only = t.BoolOr("report_only", false);
}

Criterion ReadCriterion(TableReader& t, const std::string& name, const AcceptanceOptions& opt) {
  Criterion c;
  c.name = name;
  c.where = t.Where("");
  std::string allowed;
  for (const auto& k : kChecks) allowed += std::string(allowed.empty() ? "" : " ") + k.name;
  const std::string check = t.String("check");
  bool known = false;
  for (const auto& k : kChecks)
    if (check == k.name) {
      c.check = k.kind;
      known = true;
    }
  if (!known) t.Fail("check", "\"" + check + "\" is not a check (expected one of: " + allowed + ")");
  c.label = t.StringOr("label", "");
  ReadWhere(t, c);
  ReadApplicability(t, c, opt);
  ReadLimit(t, c);
  if (c.check == CheckKind::kOvershoot && c.anchor != Anchor::kSetpoint && c.anchor != Anchor::kWindow) {
    t.Fail("during", "overshoot needs during = \"setpoint\" (or a named window starting at the step)");
  }
  t.Finish();
  return c;
}

// ---- the scenario's events, as the windows see them --------------------------------------------
struct Fault {
  double t_on, t_ramp_end, t_clear;
  std::array<bool, 3> phases;
  double jump_abs_deg;
};

bool IsFault(const GridEvent& g) { return !g.clear && (g.residual_pu || g.phase_jump_deg); }

std::vector<Fault> Faults(const Scenario& sc) {
  std::vector<Fault> out;
  for (std::size_t i = 0; i < sc.grid.size(); ++i) {
    const GridEvent& g = sc.grid[i];
    if (!IsFault(g)) continue;
    Fault f{g.t_s, g.t_s + g.ramp_s, sc.duration_s, g.phases, g.phase_jump_deg ? std::abs(*g.phase_jump_deg) : 0.0};
    for (std::size_t j = i + 1; j < sc.grid.size(); ++j) {
      const GridEvent& h = sc.grid[j];
      if (h.clear && h.t_s > g.t_s &&
          ((h.phases[0] && g.phases[0]) || (h.phases[1] && g.phases[1]) || (h.phases[2] && g.phases[2]))) {
        f.t_clear = h.t_s;
        break;
      }
    }
    out.push_back(f);
  }
  return out;
}

std::vector<double> EventTimes(const Scenario& sc) {
  std::vector<double> t;
  for (const auto& s : sc.setpoints) t.push_back(s.t_s);
  for (const auto& g : sc.grid) t.push_back(g.t_s);
  std::sort(t.begin(), t.end());
  return t;
}

double NextEvent(const std::vector<double>& times, double t, double end) {
  for (double e : times)
    if (e > t + 1e-12) return e;
  return end;
}

void SetFaultState(const std::vector<Fault>& faults, WindowInstance* w) {
  for (const Fault& f : faults) {
    if (f.t_on <= w->t0_s + 1e-12 && w->t0_s < f.t_clear) {
      for (int x = 0; x < 3; ++x) w->faulty[x] = w->faulty[x] || f.phases[x];
      w->jump_abs_deg = std::max(w->jump_abs_deg, f.jump_abs_deg);
    }
  }
}

}  // namespace

const char* CheckName(CheckKind k) {
  for (const auto& c : kChecks)
    if (c.kind == k) return c.name;
  return "?";
}

const char* AnchorName(Anchor a) {
  if (a == Anchor::kWindow) return "window";
  for (const auto& x : kAnchors)
    if (x.anchor == a) return x.name;
  return "?";
}

std::vector<std::string> TripCauseNames() {
  std::vector<std::string> out{"any"};
  for (std::size_t c = 1; c < names::kTripCauses.size(); ++c) out.emplace_back(names::kTripCauses[c]);
  return out;
}

std::vector<Criterion> ParseAcceptance(TableReader& acc, const AcceptanceOptions& opt) {
  std::vector<Criterion> out;
  for (const std::string& name : acc.Keys()) {
    if (!ValidName(name)) {
      acc.Fail(name, "criterion names are 1-48 characters of A-Z, a-z, 0-9, _ and -");
    }
    TableReader t = acc.Table(name);
    out.push_back(ReadCriterion(t, name, opt));
  }
  acc.Finish();
  return out;
}

std::vector<WindowInstance> ResolveWindows(const Criterion& c, const Scenario& sc) {
  std::vector<WindowInstance> out;
  const std::vector<double> times = EventTimes(sc);
  const std::vector<Fault> faults = Faults(sc);
  const double end = sc.duration_s;
  auto add = [&](std::string label, double ev, double t0, double t1, const Fault* anchor_fault) {
    WindowInstance w;
    w.label = std::move(label);
    w.event_t_s = ev;
    w.t0_s = t0;
    w.t1_s = std::min(t1, end);
    SetFaultState(faults, &w);
    if (anchor_fault) {
      w.jump_abs_deg = std::max(w.jump_abs_deg, anchor_fault->jump_abs_deg);
      for (int x = 0; x < 3; ++x) w.faulty[x] = w.faulty[x] || anchor_fault->phases[x];
    }
    if (c.jump_below_deg && !(w.jump_abs_deg < *c.jump_below_deg)) return;
    if (c.jump_at_least_deg && !(w.jump_abs_deg >= *c.jump_at_least_deg)) return;
    for (int x = 0; x < 3; ++x) {
      w.phases[x] = c.phase_select == PhaseSelect::kSet    ? c.phases[x]
                    : c.phase_select == PhaseSelect::kFaulty ? w.faulty[x]
                                                             : !w.faulty[x];
    }
    out.push_back(w);
  };
  int n = 0;
  switch (c.anchor) {
    case Anchor::kWindow:
      for (const Window& w : sc.windows)
        if (w.name == c.window) add(w.name, w.t0_s, w.t0_s, w.t1_s, nullptr);
      break;
    case Anchor::kRun: add("run", kStartupS, kStartupS + c.from_s, end + c.to_s, nullptr); break;
    case Anchor::kPre: {
      const double first = times.empty() ? end : times.front();
      add("pre", kStartupS, kStartupS + c.from_s, first + c.to_s, nullptr);
      break;
    }
    case Anchor::kFault:
      for (const Fault& f : faults) {
        const double stop = c.until_next ? NextEvent(times, f.t_on, end) : f.t_clear;
        add("fault#" + std::to_string(++n), f.t_on, f.t_ramp_end + c.from_s, stop + c.to_s, &f);
      }
      break;
    case Anchor::kClear:
    case Anchor::kFrequency:
      for (const GridEvent& g : sc.grid) {
        const bool match = c.anchor == Anchor::kClear ? g.clear : (!g.clear && g.frequency_hz.has_value());
        if (!match) continue;
        add(std::string(AnchorName(c.anchor)) + "#" + std::to_string(++n), g.t_s, g.t_s + g.ramp_s + c.from_s,
            NextEvent(times, g.t_s, end) + c.to_s, nullptr);
      }
      break;
    case Anchor::kSetpoint:
      for (const SetpointEvent& s : sc.setpoints) {
        add("setpoint#" + std::to_string(++n), s.t_s, s.t_s + c.from_s, NextEvent(times, s.t_s, end) + c.to_s, nullptr);
      }
      break;
  }
  return out;
}

void ValidateAcceptance(const Scenario& sc, const std::vector<Criterion>& criteria) {
  auto fail = [&](const Criterion& c, const std::string& what) {
    throw config::ConfigError(c.where + ": acceptance." + c.name + ": " + what);
  };
  auto has_window = [&](const std::string& n) {
    return std::any_of(sc.windows.begin(), sc.windows.end(), [&](const Window& w) { return w.name == n; });
  };
  for (const Criterion& c : criteria) {
    if (c.anchor == Anchor::kWindow && !has_window(c.window)) {
      fail(c, "window \"" + c.window + "\" is not a [[window]] of " + sc.file);
    }
    if (!c.reference.empty() && !has_window(c.reference)) {
      fail(c, "reference \"" + c.reference + "\" is not a [[window]] of " + sc.file);
    }
    if (c.check == CheckKind::kTrip) continue;
    Criterion any = c;  // the windows regardless of the jump conditions: does the anchor exist at all?
    any.jump_below_deg.reset();
    any.jump_at_least_deg.reset();
    const std::vector<WindowInstance> ws = ResolveWindows(any, sc);
    if (ws.empty()) fail(c, std::string("the scenario has no ") + AnchorName(c.anchor) + " event (during = \"" +
                                AnchorName(c.anchor) + "\")");
    for (const WindowInstance& w : ws) {
      if (w.t1_s <= w.t0_s) {
        fail(c, "window " + w.label + " [" + std::to_string(w.t0_s) + ", " + std::to_string(w.t1_s) +
                    ") s is empty (check from_s / to_s against the scenario's events)");
      }
    }
  }
}

}  // namespace svoc::sim
