#include "rt_app/fault/scpi_profile.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <regex>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/fault/errors.hpp"

namespace svoc::fault {
namespace {

using Ctx = std::map<std::string, std::string>;

std::string Fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s == "-0" || s.rfind("-0.", 0) == 0) {  // no "-0.00"
    bool zero = true;
    for (char c : s) zero = zero && (c == '-' || c == '0' || c == '.');
    if (zero) s = s.substr(1);
  }
  return s;
}
std::string V(double v) { return Fmt(v, 2); }
std::string S(double s) { return Fmt(s, 4); }
std::string Ms(double s) { return Fmt(s * 1e3, 1); }
std::string Hz(double f) { return Fmt(f, 2); }

std::string JoinList(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

// Dummy contexts with every key of a scope, to validate templates at load.
Ctx OnceKeys() {
  return {{"v_nom", "x"}, {"f_nom", "x"}, {"f", "x"}, {"program", "x"}, {"dwell_list", "x"},
          {"dwell_ms_list", "x"}, {"n_points", "x"}, {"segments", "x"}, {"ramp_s", "x"}, {"ramp_ms", "x"},
          {"jump_deg", "x"}};
}
Ctx PhaseKeys() {
  Ctx c = OnceKeys();
  for (const char* k : {"phase", "v", "slew", "v_start_list", "v_end_list", "v_list", "slew_list"}) c[k] = "x";
  return c;
}
Ctx SegmentKeys() {
  Ctx c = OnceKeys();
  for (const char* k : {"seg", "v1", "v2", "v3", "v_start1", "v_start2", "v_start3", "dwell_s", "dwell_ms"}) c[k] = "x";
  return c;
}

}  // namespace

std::string Render(const std::string& tmpl, const Ctx& ctx, const std::string& where) {
  std::string out;
  std::size_t i = 0;
  while (i < tmpl.size()) {
    const char c = tmpl[i];
    if (c != '{') {
      out += c;
      ++i;
      continue;
    }
    const std::size_t close = tmpl.find('}', i);
    if (close == std::string::npos) throw InputError(where + ": unterminated '{' in template \"" + tmpl + "\"");
    const std::string key = tmpl.substr(i + 1, close - i - 1);
    const auto it = ctx.find(key);
    if (it == ctx.end()) {
      std::string keys;
      for (const auto& [k, v] : ctx) keys += (keys.empty() ? "" : ", ") + k;
      throw InputError(where + ": unknown placeholder {" + key + "} in \"" + tmpl + "\" (allowed here: " + keys + ")");
    }
    out += it->second;
    i = close + 1;
  }
  return out;
}

ScpiProfile LoadProfile(const std::string& path) {
  const toml::table root = config::ParseFile(path);
  config::TableReader r(root, path);
  ScpiProfile p;
  p.file = path;
  config::TableReader pr = r.Table("profile");
  p.name = pr.String("name");
  p.vendor = pr.String("vendor");
  p.manual = pr.String("manual");
  p.idn_pattern = pr.String("idn_pattern");
  try {
    std::regex re(p.idn_pattern, std::regex::ECMAScript | std::regex::icase);
  } catch (const std::regex_error& e) {
    pr.Fail("idn_pattern", std::string("not a valid regular expression: ") + e.what());
  }
  const std::string term = pr.String("terminator", {"LF", "CRLF", "CR"});
  p.terminator = term == "LF" ? "\n" : term == "CRLF" ? "\r\n" : "\r";
  p.identify = pr.StringOr("identify", "*IDN?");
  p.sync_query = pr.StringOr("sync_query", "");
  p.sync_reply = pr.StringOr("sync_reply", "1");
  p.min_dwell_s = pr.NumberOr("min_dwell_s", 0.001, 1e-5, 1.0, "s");
  p.program = static_cast<int>(pr.IntegerOr("program", 1, 0, 99));
  p.pulse_all_phases = pr.BoolOr("pulse_all_phases", false);
  p.pulse_segment = pr.StringOr("pulse_segment", "");
  p.pulse_segment_join = pr.StringOr("pulse_segment_join", ",");
  if (pr.Has("phase_ids")) {
    const auto v = root["profile"]["phase_ids"].as_array();
    if (!v || v->size() != 3) pr.Fail("phase_ids", "must be an array of 3 strings (the ids of phases a, b, c)");
    for (std::size_t i = 0; i < 3; ++i) {
      const auto* s = (*v)[i].as_string();
      if (!s) pr.Fail("phase_ids", "must be an array of 3 strings");
      p.phase_ids[i] = s->get();
    }
  }

  // Operations: arrays of strings are read straight from the table (TableReader reads scalars).
  const toml::table* ops = root["ops"].as_table();
  if (!ops) r.Fail("ops", "missing table [ops]");
  config::TableReader opr = r.Table("ops");
  struct Spec { const char* name; ScpiOp* op; bool required; };
  const Spec specs[] = {{"status", &p.status, true},     {"step", &p.step, true},   {"pulse", &p.pulse, true},
                        {"frequency", &p.frequency, false}, {"phase_jump", &p.phase_jump, false},
                        {"abort", &p.abort, true},       {"restore", &p.restore, true}};
  for (const auto& [k, v] : *ops) {
    bool known = false;
    for (const Spec& s : specs) known = known || k.str() == s.name;
    if (!known) opr.Fail(k.str(), "unknown operation (allowed: status, step, pulse, frequency, phase_jump, abort, restore)");
  }
  for (const Spec& s : specs) {
    const toml::table* t = (*ops)[s.name].as_table();
    if (!t) {
      if (s.required) opr.Fail(s.name, "missing operation [ops." + std::string(s.name) + "]");
      continue;
    }
    config::TableReader tr(*t, path, "ops." + std::string(s.name));
    s.op->present = true;
    s.op->manual = tr.String("manual");
    if (s.op->manual.size() < 8) tr.Fail("manual", "must cite the manual section the templates follow");
    auto lines = [&](const char* key, std::vector<std::string>* out, const Ctx& keys) {
      const toml::node* n = t->get(key);
      if (!n) return;
      const toml::array* a = n->as_array();
      if (!a) tr.Fail(key, "must be an array of strings");
      for (const toml::node& e : *a) {
        const auto* str = e.as_string();
        if (!str) tr.Fail(key, "must be an array of strings");
        const std::string where = path + ": ops." + s.name + "." + key;
        try {
          (void)Render(str->get(), keys, where);
        } catch (const InputError& err) {
          throw config::ConfigError(err.what());
        }
        out->push_back(str->get());
      }
    };
    lines("before", &s.op->before, OnceKeys());
    lines("per_phase", &s.op->per_phase, PhaseKeys());
    lines("after", &s.op->after, OnceKeys());
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      if (key != "manual" && key != "before" && key != "per_phase" && key != "after") {
        tr.Fail(key, "unknown key (allowed: manual, before, per_phase, after)");
      }
    }
    if (s.op->before.empty() && s.op->per_phase.empty() && s.op->after.empty()) {
      tr.Fail("manual", "the operation has no lines (give before, per_phase or after)");
    }
  }
  if (!p.pulse_segment.empty()) {
    try {
      (void)Render(p.pulse_segment, SegmentKeys(), path + ": profile.pulse_segment");
    } catch (const InputError& err) {
      throw config::ConfigError(err.what());
    }
  }
  // Unknown keys in [profile].
  static const char* kProfileKeys[] = {"name", "vendor", "manual", "idn_pattern", "terminator", "identify",
                                       "sync_query", "sync_reply", "min_dwell_s", "program", "pulse_all_phases",
                                       "pulse_segment", "pulse_segment_join", "phase_ids"};
  for (const auto& [k, v] : *root["profile"].as_table()) {
    bool known = false;
    for (const char* s : kProfileKeys) known = known || k.str() == s;
    if (!known) pr.Fail(k.str(), "unknown key");
  }
  for (const auto& [k, v] : root) {
    if (k.str() != "profile" && k.str() != "ops") r.Fail(k.str(), "unknown table (allowed: profile, ops)");
  }
  return p;
}

namespace {

void Emit(const ScpiOp& op, const std::string& opname, const std::array<bool, 3>& phases, const ScpiProfile& p,
          const Ctx& once, const std::array<Ctx, 3>& per_phase, std::vector<std::string>* out) {
  const std::string where = p.file + ": ops." + opname;
  for (const auto& t : op.before) out->push_back(Render(t, once, where + ".before"));
  for (int x = 0; x < 3; ++x) {
    if (!phases[x]) continue;
    for (const auto& t : op.per_phase) out->push_back(Render(t, per_phase[x], where + ".per_phase"));
  }
  for (const auto& t : op.after) out->push_back(Render(t, once, where + ".after"));
}

bool UsesKey(const ScpiOp& op, const std::string& key) {
  const std::string k = "{" + key + "}";
  for (const auto* v : {&op.before, &op.per_phase, &op.after})
    for (const auto& t : *v)
      if (t.find(k) != std::string::npos) return true;
  return false;
}

struct Point {
  std::array<double, 3> v0{}, v1{};
  double dwell = 0.0;
};

}  // namespace

std::vector<std::string> RestoreLines(const ScpiProfile& p, double v_nom, double f_nom) {
  Ctx once{{"v_nom", V(v_nom)}, {"f_nom", Hz(f_nom)}, {"f", Hz(f_nom)}, {"program", std::to_string(p.program)},
           {"ramp_s", S(0)}, {"ramp_ms", Ms(0)}};
  std::array<Ctx, 3> ph;
  for (int x = 0; x < 3; ++x) {
    ph[x] = once;
    ph[x]["phase"] = p.phase_ids[x];
    ph[x]["v"] = V(v_nom);
    ph[x]["slew"] = "MAX";
  }
  std::vector<std::string> out;
  Emit(p.abort, "abort", {true, true, true}, p, once, ph, &out);
  Emit(p.restore, "restore", {true, true, true}, p, once, ph, &out);
  return out;
}

namespace {

Ctx PhaseCtx(const ScpiProfile& p, const Ctx& once, int x, double v, const std::string& slew) {
  Ctx c = once;
  c["phase"] = p.phase_ids[x];
  c["v"] = V(v);
  c["slew"] = slew;
  return c;
}

bool ResidualOnly(const sim::GridEvent& e) { return !e.clear && e.residual_pu && !e.phase_jump_deg && !e.frequency_hz; }
bool ClearOnly(const sim::GridEvent& e) { return e.clear && !e.phase_jump_deg && !e.frequency_hz; }

// A span: from an event that leaves nominal (every phase at nominal before it, amplitude only) to the
// first event after which every phase is back at nominal, all of them amplitude-only, as the list of
// points the source plays by itself. Open (the plan leaves a phase away from nominal): closed by the
// source at open_hold_s after the span's start. Empty if the span cannot be timed by the source (a
// ramp overlapping the next event, a hold shorter than min_dwell_s, a frequency / phase event in it).
struct Span {
  std::size_t last = 0;  // index of its last event
  std::vector<Point> pts;
  std::array<bool, 3> phases{};  // phases it touches
};

std::optional<Span> FindSpan(const ScpiProfile& p, const Plan& plan, std::size_t first, double v_nom, double open_hold_s) {
  Span sp;
  std::array<double, 3> v{v_nom, v_nom, v_nom};
  double t = plan.grid[first].t_s;
  auto add = [&](const std::array<double, 3>& v0, const std::array<double, 3>& v1, double dwell) {
    sp.pts.push_back(Point{v0, v1, dwell});
  };
  for (std::size_t k = first; k < plan.grid.size(); ++k) {
    const sim::GridEvent& e = plan.grid[k];
    if (!ResidualOnly(e) && !ClearOnly(e)) return std::nullopt;
    const double gap = e.t_s - t;
    if (gap < -1e-12 || (gap > 1e-12 && gap < p.min_dwell_s + 1e-12)) return std::nullopt;
    if (gap > 1e-12) add(v, v, gap);
    std::array<double, 3> to = v;
    for (int x = 0; x < 3; ++x) {
      if (!e.phases[x]) continue;
      to[x] = e.clear ? v_nom : *e.residual_pu * v_nom;
      sp.phases[x] = true;
    }
    if (e.ramp_s > 0) add(v, to, e.ramp_s);
    v = to;
    t = e.t_s + e.ramp_s;
    bool nominal = true;
    for (int x = 0; x < 3; ++x) nominal = nominal && std::abs(v[x] - v_nom) < 1e-9;
    if (nominal) {
      if (e.ramp_s <= 0) add(v, v, p.min_dwell_s);  // a point at nominal ends the transient
      sp.last = k;
      return sp;
    }
  }
  // Open: the source itself brings it back after open_hold_s (the bench's max_duration_s).
  const double hold = plan.grid[first].t_s + open_hold_s - t;
  if (open_hold_s <= 0 || hold < p.min_dwell_s) return std::nullopt;
  add(v, v, hold);
  add({v_nom, v_nom, v_nom}, {v_nom, v_nom, v_nom}, p.min_dwell_s);
  sp.last = plan.grid.size() - 1;
  return sp;
}

// The transient of a span: the profile's pulse operation (a LIST / program segments).
ScpiStep CompileTransient(const ScpiProfile& p, const Plan& plan, std::size_t first, const Span& sp, double v_nom,
                          const Ctx& base) {
  const sim::GridEvent& e = plan.grid[first];
  const std::vector<Point>& pts = sp.pts;
  ScpiStep st;
  st.t_s = e.t_s;
  Ctx once = base;
  std::vector<std::string> dwell, dwell_ms, segs;
  for (const Point& pt : pts) {
    dwell.push_back(S(pt.dwell));
    dwell_ms.push_back(Ms(pt.dwell));
  }
  if (!p.pulse_segment.empty()) {
    // Program segments ramp from the previous segment's value to theirs over their time: a step
    // becomes a ramp of min_dwell_s, then the rest of the point holds.
    std::vector<Point> seg_pts;
    std::array<double, 3> prev{v_nom, v_nom, v_nom};
    for (const Point& pt : pts) {
      bool step = false;
      for (int x = 0; x < 3; ++x) step = step || std::abs(pt.v0[x] - prev[x]) > 1e-9;
      Point rest = pt;
      if (step) {
        seg_pts.push_back(Point{prev, pt.v0, p.min_dwell_s});
        rest.dwell -= p.min_dwell_s;
      }
      if (rest.dwell > 1e-9) seg_pts.push_back(rest);
      prev = pt.v1;
    }
    for (std::size_t k = 0; k < seg_pts.size(); ++k) {
      Ctx sc = once;
      sc["seg"] = std::to_string(k + 1);
      for (int x = 0; x < 3; ++x) {
        sc["v" + std::to_string(x + 1)] = V(seg_pts[k].v1[x]);
        sc["v_start" + std::to_string(x + 1)] = V(seg_pts[k].v0[x]);
      }
      sc["dwell_s"] = S(seg_pts[k].dwell);
      sc["dwell_ms"] = Ms(seg_pts[k].dwell);
      segs.push_back(Render(p.pulse_segment, sc, p.file + ": profile.pulse_segment"));
    }
  }
  std::string joined;
  for (const auto& sg : segs) joined += (joined.empty() ? "" : p.pulse_segment_join) + sg;
  once["dwell_list"] = JoinList(dwell);
  once["dwell_ms_list"] = JoinList(dwell_ms);
  once["n_points"] = std::to_string(pts.size());
  once["segments"] = joined;
  once["ramp_s"] = S(e.ramp_s);
  once["ramp_ms"] = Ms(e.ramp_s);
  once["jump_deg"] = "0";
  std::array<Ctx, 3> ph;
  for (int x = 0; x < 3; ++x) {
    double v_off = v_nom;  // the phase's first value away from nominal, {v}
    for (const Point& pt : pts) {
      if (std::abs(pt.v1[x] - v_nom) > 1e-9) {
        v_off = pt.v1[x];
        break;
      }
    }
    ph[x] = PhaseCtx(p, once, x, v_off, "MAX");
    std::vector<std::string> v0, v1, slew;
    for (const Point& pt : pts) {
      v0.push_back(V(pt.v0[x]));
      v1.push_back(V(pt.v1[x]));
      const bool ramp = std::abs(pt.v1[x] - pt.v0[x]) > 1e-9;
      slew.push_back(ramp ? Fmt(std::abs(pt.v1[x] - pt.v0[x]) / pt.dwell, 1) : "MAX");
    }
    ph[x]["v_start_list"] = JoinList(v0);
    ph[x]["v_end_list"] = JoinList(v1);
    ph[x]["v_list"] = JoinList(v1);
    ph[x]["slew_list"] = JoinList(slew);
  }
  const std::array<bool, 3> which = p.pulse_all_phases ? std::array<bool, 3>{true, true, true} : sp.phases;
  Emit(p.pulse, "pulse", which, p, once, ph, &st.lines);
  for (const Point& pt : pts) st.busy_s += pt.dwell;
  char buf[200];
  if (sp.last == first + 1 && plan.grid[sp.last].clear && plan.grid[sp.last].phases == e.phases) {
    std::snprintf(buf, sizeof buf, "%s to %.3f pu for %.3f s, then nominal (transient on the source)",
                  sim::PhasesName(e.phases).c_str(), *e.residual_pu, plan.grid[sp.last].t_s - e.t_s);
  } else {
    std::snprintf(buf, sizeof buf, "%s: %zu events in %.3f s, then nominal (one transient on the source)",
                  sim::PhasesName(sp.phases).c_str(), sp.last - first + 1, st.busy_s);
  }
  st.label = buf;
  return st;
}

}  // namespace

std::vector<ScpiStep> CompileScpi(const ScpiProfile& p, const Plan& plan, double v_nom, double f_nom, double open_hold_s) {
  std::vector<ScpiStep> steps;
  std::array<double, 3> v_now{v_nom, v_nom, v_nom};
  bool freq_off = false;  // a frequency change not yet cleared
  const Ctx base{{"v_nom", V(v_nom)}, {"f_nom", Hz(f_nom)}, {"f", Hz(f_nom)}, {"program", std::to_string(p.program)}};

  for (std::size_t i = 0; i < plan.grid.size(); ++i) {
    const sim::GridEvent& e = plan.grid[i];
    const std::string ev = "event " + std::to_string(i + 1) + " (" + DescribeEvent(e) + ")";

    if (e.phase_jump_deg) {
      if (!p.phase_jump.present) {
        throw InputError(ev + ": profile " + p.name + " has no phase_jump operation (phase jumps need the "
                         "virtual target, or a profile with a verified [ops.phase_jump])");
      }
    }
    if (e.frequency_hz) {
      if (!p.frequency.present) throw InputError(ev + ": profile " + p.name + " cannot change the frequency");
      if (e.phases != std::array<bool, 3>{true, true, true}) {
        throw InputError(ev + ": a real AC source sets one frequency for all phases; give phases abc");
      }
    }

    // Every amplitude deviation the source can time itself is ONE transient (LIST / program
    // segments), from leaving nominal to being back: if the host dies mid-way (killed, power, ssh),
    // the source still returns to nominal on its own timer.
    bool nominal = !freq_off;
    for (int x = 0; x < 3; ++x) nominal = nominal && std::abs(v_now[x] - v_nom) < 1e-9;
    if (nominal && ResidualOnly(e)) {
      if (const std::optional<Span> sp = FindSpan(p, plan, i, v_nom, open_hold_s)) {
        steps.push_back(CompileTransient(p, plan, i, *sp, v_nom, base));
        i = sp->last;
        continue;
      }
    }

    ScpiStep st;
    st.t_s = e.t_s;
    st.label = e.label.empty() ? DescribeEvent(e) : e.label;
    Ctx once = base;
    once["ramp_s"] = S(e.ramp_s);
    once["ramp_ms"] = Ms(e.ramp_s);
    once["jump_deg"] = e.phase_jump_deg ? Fmt(*e.phase_jump_deg, 1) : "0";
    if (e.clear) {
      if (e.ramp_s > 0) {
        if (!UsesKey(p.step, "slew") && !UsesKey(p.step, "ramp_s") && !UsesKey(p.step, "ramp_ms")) {
          throw InputError(ev + ": profile " + p.name + " cannot ramp an immediate change; use --ramp 0ms "
                           "or pair the event with a clear (--for)");
        }
        std::array<Ctx, 3> ph;
        for (int x = 0; x < 3; ++x) {
          ph[x] = PhaseCtx(p, once, x, v_nom, Fmt(std::abs(v_nom - v_now[x]) / e.ramp_s, 1));
        }
        Emit(p.step, "step", e.phases, p, once, ph, &st.lines);
      } else {
        std::array<Ctx, 3> ph;
        for (int x = 0; x < 3; ++x) ph[x] = PhaseCtx(p, once, x, v_nom, "MAX");
        Emit(p.abort, "abort", {true, true, true}, p, once, ph, &st.lines);
        Emit(p.restore, "restore", e.phases, p, once, ph, &st.lines);
      }
      for (int x = 0; x < 3; ++x)
        if (e.phases[x]) v_now[x] = v_nom;
      if (e.phases == std::array<bool, 3>{true, true, true}) freq_off = false;
      steps.push_back(st);
      continue;
    }
    if (e.residual_pu) {
      if (e.ramp_s > 0 && !UsesKey(p.step, "slew") && !UsesKey(p.step, "ramp_s") && !UsesKey(p.step, "ramp_ms")) {
        throw InputError(ev + ": profile " + p.name + " cannot ramp an open-ended change; use --ramp 0ms or --for");
      }
      std::array<Ctx, 3> ph;
      const double v = *e.residual_pu * v_nom;
      for (int x = 0; x < 3; ++x) {
        ph[x] = PhaseCtx(p, once, x, v, e.ramp_s > 0 ? Fmt(std::abs(v - v_now[x]) / e.ramp_s, 1) : "MAX");
      }
      Emit(p.step, "step", e.phases, p, once, ph, &st.lines);
      for (int x = 0; x < 3; ++x)
        if (e.phases[x]) v_now[x] = v;
    }
    if (e.frequency_hz) {
      if (e.ramp_s > 0 && !UsesKey(p.frequency, "ramp_s") && !UsesKey(p.frequency, "ramp_ms")) {
        throw InputError(ev + ": profile " + p.name + " cannot ramp the frequency; use --ramp 0ms");
      }
      once["f"] = Hz(*e.frequency_hz);
      std::array<Ctx, 3> ph;
      for (int x = 0; x < 3; ++x) ph[x] = PhaseCtx(p, once, x, v_now[x], "MAX");
      Emit(p.frequency, "frequency", e.phases, p, once, ph, &st.lines);
      freq_off = std::abs(*e.frequency_hz - f_nom) > 1e-9;
    }
    if (e.phase_jump_deg) {
      std::array<Ctx, 3> ph;
      for (int x = 0; x < 3; ++x) ph[x] = PhaseCtx(p, once, x, v_now[x], "MAX");
      Emit(p.phase_jump, "phase_jump", e.phases, p, once, ph, &st.lines);
    }
    steps.push_back(st);
  }
  return steps;
}

}  // namespace svoc::fault
