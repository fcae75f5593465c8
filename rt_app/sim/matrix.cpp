#include "rt_app/sim/matrix.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/sim/metrics.hpp"

namespace svoc::sim {
namespace {

using config::TableReader;

struct Defaults {
  double p_total_w = 600.0, q_total_var = 0.0;
  double t_event_s = 0.5, settle_s = 1.5;
  double load_r_ohm = 25.0, load_l_h = 10e-3;
};

std::string Num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  std::string s = b;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a TOML float
  return s;
}

// 0.05 -> "0p05", -30 -> "m30": case-name tags of [a-z0-9_].
std::string Tag(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", std::abs(v));
  std::string s = b;
  std::replace(s.begin(), s.end(), '.', 'p');
  return (v < 0 ? "m" : "") + s;
}

bool ValidName(const std::string& s) {
  return !s.empty() && s.size() <= 40 && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

std::string PerPhase(const PowerSetpoint& sp) {
  return "p_w = [" + Num(sp.p_w[0]) + ", " + Num(sp.p_w[1]) + ", " + Num(sp.p_w[2]) + "]\nq_var = [" +
         Num(sp.q_var[0]) + ", " + Num(sp.q_var[1]) + ", " + Num(sp.q_var[2]) + "]\n";
}

double Total(const control::Abc& v) { return v[0] + v[1] + v[2]; }

// One generated case before its acceptance is attached: events and windows as scenario TOML.
struct Draft {
  std::string name, description;
  std::map<std::string, std::string> params;
  double duration_s = 0.0;
  bool load = false;
  std::ostringstream body;

  void Fault(double t, const std::string& phases, double residual, double jump) {
    body << "[[grid]]\nt_s = " << Num(t) << "\nphases = \"" << phases << "\"\nresidual_pu = " << Num(residual) << "\n";
    if (jump != 0.0) body << "phase_jump_deg = " << Num(jump) << "\n";
  }
  void Frequency(double t, double f, double ramp) {
    body << "[[grid]]\nt_s = " << Num(t) << "\nphases = \"abc\"\nfrequency_hz = " << Num(f) << "\n";
    if (ramp > 0) body << "ramp_s = " << Num(ramp) << "\n";
  }
  void Clear(double t, const std::string& phases, double ramp = 0.0) {
    body << "[[grid]]\nt_s = " << Num(t) << "\nphases = \"" << phases << "\"\nclear = true\n";
    if (ramp > 0) body << "ramp_s = " << Num(ramp) << "\n";
  }
  void Setpoint(double t, const PowerSetpoint& sp) { body << "[[setpoint]]\nt_s = " << Num(t) << "\n" << PerPhase(sp); }
  void Window(const std::string& window, double t0, double t1) {
    if (t1 > t0 + 0.02) body << "[[window]]\nname = \"" << window << "\"\nt0_s = " << Num(t0) << "\nt1_s = " << Num(t1) << "\n";
  }
};

struct Family {
  std::string name, kind;
  std::vector<bool> loads{false};
  PowerSetpoint initial;
  Defaults d;
};

std::string Suffix(bool load) { return load ? "_load" : ""; }

std::vector<std::string> PhaseSets(TableReader& t, const char* key) {
  std::vector<std::string> v = t.StringArray(key, 1);
  for (const std::string& p : v) {
    std::array<bool, 3> f{};
    if (!ParsePhases(p, &f)) t.Fail(key, "\"" + p + "\" is not a phase set (expected a, b, c, ab, bc, ca or abc)");
  }
  return v;
}

std::vector<PowerSetpoint> Steps(TableReader& t) {
  std::vector<PowerSetpoint> out;
  for (TableReader& s : t.TableArray("steps", false)) {
    out.push_back(ReadSetpoint(s));
    s.Finish();
  }
  return out;
}

void Begin(Draft& c, const Family& f, const std::string& tag, bool load, double end) {
  c.name = f.name + "_" + tag + Suffix(load);
  c.load = load;
  c.duration_s = end;
  c.params["load"] = load ? "true" : "false";
  c.Window("pre", kStartupS, f.d.t_event_s);
}

void GenFault(TableReader& t, const Family& f, std::vector<Draft>* out) {
  const auto phases = PhaseSets(t, "phases");
  const auto residuals = t.NumberList("residual_pu", 1, 0.0, 1.2, "pu");
  const auto jumps = t.Has("phase_jump_deg") ? t.NumberList("phase_jump_deg", 1, -180.0, 180.0, "deg") : std::vector<double>{0.0};
  const auto durations = t.NumberList("duration_s", 1, 0.001, 60.0, "s");
  const double t0 = f.d.t_event_s;
  for (bool load : f.loads)
    for (const auto& ph : phases)
      for (double r : residuals)
        for (double j : jumps)
          for (double d : durations) {
            Draft& c = out->emplace_back();
            Begin(c, f, ph + "_r" + Tag(r) + "_j" + Tag(j) + "_d" + Tag(d * 1000) + "ms", load, t0 + d + f.d.settle_s);
            c.description = f.name + ": phases " + ph + " to " + Num(r) + " pu, phase jump " + Num(j) + " deg, for " +
                            Num(d) + " s" + (load ? ", RL load" : "");
            c.Fault(t0, ph, r, j);
            c.Clear(t0 + d, ph);
            c.Window("fault", t0, t0 + d);
            c.Window("post", t0 + d, c.duration_s);
            c.params["phases"] = ph;
            c.params["residual_pu"] = Num(r);
            c.params["phase_jump_deg"] = Num(j);
            c.params["fault_s"] = Num(d);
          }
}

void GenDoubleFault(TableReader& t, const Family& f, std::vector<Draft>* out) {
  const auto first = PhaseSets(t, "first"), second = PhaseSets(t, "second");
  if (first.size() != second.size()) t.Fail("second", "must pair up with first (same number of phase sets)");
  for (std::size_t i = 0; i < first.size(); ++i)
    if (first[i] == second[i]) t.Fail("second", "pair " + std::to_string(i) + ": the second fault must be on other phases");
  const auto residuals = t.NumberList("residual_pu", 1, 0.0, 1.2, "pu");
  const auto durations = t.NumberList("duration_s", 1, 0.001, 60.0, "s");
  const double gap = t.NumberOr("gap_s", 0.2, 0.001, 60.0, "s from the first fault's clearing to the second's onset");
  const double t0 = f.d.t_event_s;
  for (bool load : f.loads)
    for (std::size_t i = 0; i < first.size(); ++i)
      for (double r : residuals)
        for (double d : durations) {
          const double t2 = t0 + d + gap;
          Draft& c = out->emplace_back();
          Begin(c, f, first[i] + "_then_" + second[i] + "_r" + Tag(r) + "_d" + Tag(d * 1000) + "ms", load, t2 + d + f.d.settle_s);
          c.description = f.name + ": phases " + first[i] + ", then " + second[i] + " " + Num(gap) + " s after its clearing, to " +
                          Num(r) + " pu for " + Num(d) + " s each" + (load ? ", RL load" : "");
          c.Fault(t0, first[i], r, 0.0);
          c.Clear(t0 + d, first[i]);
          c.Fault(t2, second[i], r, 0.0);
          c.Clear(t2 + d, second[i]);
          c.Window("fault1", t0, t0 + d);
          c.Window("fault2", t2, t2 + d);
          c.Window("post", t2 + d, c.duration_s);
          c.params["phases"] = first[i] + ">" + second[i];
          c.params["residual_pu"] = Num(r);
          c.params["fault_s"] = Num(d);
        }
}

void GenFrequencyStep(TableReader& t, const Family& f, std::vector<Draft>* out) {
  const auto freqs = t.NumberList("frequency_hz", 1, 45.0, 55.0, "Hz");
  const double hold = t.NumberOr("hold_s", 1.5, 0.05, 600.0, "s");
  const double t0 = f.d.t_event_s;
  for (bool load : f.loads)
    for (double fr : freqs) {
      Draft& c = out->emplace_back();
      Begin(c, f, "f" + Tag(fr), load, t0 + hold + f.d.settle_s);
      c.description = f.name + ": grid frequency step to " + Num(fr) + " Hz for " + Num(hold) + " s, then back" +
                      (load ? ", RL load" : "");
      c.Frequency(t0, fr, 0.0);
      c.Clear(t0 + hold, "abc");
      c.Window("hold", t0, t0 + hold);
      c.Window("post", t0 + hold, c.duration_s);
      c.params["frequency_hz"] = Num(fr);
    }
}

void GenFrequencyRamp(TableReader& t, const Family& f, double f_n, std::vector<Draft>* out) {
  const auto rocofs = t.NumberList("rocof_hz_s", 1, -10.0, 10.0, "Hz/s");
  const auto band = t.Has("band_hz") ? t.NumberArray("band_hz", 2, 45.0, 55.0, "Hz") : std::vector<double>{47.5, 51.5};
  if (!(band[0] < f_n && f_n < band[1])) t.Fail("band_hz", "must be [low, high] around the nominal " + Num(f_n) + " Hz");
  const double hold = t.NumberOr("hold_s", 1.5, 0.05, 600.0, "s at the band edge");
  const double t0 = f.d.t_event_s;
  for (double r : rocofs)
    if (r == 0.0) t.Fail("rocof_hz_s", "0 is not a ramp");
  for (bool load : f.loads)
    for (double r : rocofs) {
      const double edge = r < 0 ? band[0] : band[1];
      const double ramp = std::abs(edge - f_n) / std::abs(r);
      const double back = t0 + ramp + hold;
      Draft& c = out->emplace_back();
      Begin(c, f, "rocof" + Tag(r) + "_to" + Tag(edge), load, back + ramp + f.d.settle_s);
      c.description = f.name + ": grid frequency ramp at " + Num(r) + " Hz/s to " + Num(edge) + " Hz, held " + Num(hold) +
                      " s, back at the same rate" + (load ? ", RL load" : "");
      c.Frequency(t0, edge, ramp);
      c.Clear(back, "abc", ramp);
      c.Window("ramp", t0, t0 + ramp);
      c.Window("hold", t0 + ramp, back);
      c.Window("return", back, back + ramp);
      c.Window("post", back + ramp, c.duration_s);
      c.params["rocof_hz_s"] = Num(r);
      c.params["frequency_hz"] = Num(edge);
    }
}

std::string StepTag(const PowerSetpoint& sp) {
  return "p" + Tag(std::round(Total(sp.p_w))) + "_q" + Tag(std::round(Total(sp.q_var)));
}

std::string StepText(const PowerSetpoint& sp) {
  return "P* " + Num(Total(sp.p_w)) + " W, Q* " + Num(Total(sp.q_var)) + " var";
}

void GenSetpointStep(TableReader& t, const Family& f, std::vector<Draft>* out) {
  const auto steps = Steps(t);
  const double t0 = f.d.t_event_s;
  for (bool load : f.loads)
    for (std::size_t i = 0; i < steps.size(); ++i) {
      Draft& c = out->emplace_back();
      Begin(c, f, StepTag(steps[i]), load, t0 + f.d.settle_s);
      c.description = f.name + ": setpoint step to " + StepText(steps[i]) + (load ? ", RL load" : "");
      c.Setpoint(t0, steps[i]);
      c.Window("after", t0, c.duration_s);
      c.params["step"] = StepText(steps[i]);
    }
}

void GenSetpointInFault(TableReader& t, const Family& f, std::vector<Draft>* out) {
  const auto phases = PhaseSets(t, "phases");
  const auto residuals = t.NumberList("residual_pu", 1, 0.0, 1.2, "pu");
  const double fault_s = t.NumberOr("fault_s", 1.0, 0.05, 60.0, "s");
  const double after = t.NumberOr("step_after_s", 0.5, 0.01, 60.0, "s after the onset");
  if (after >= fault_s) t.Fail("step_after_s", "must be before the clearing (< fault_s = " + Num(fault_s) + " s)");
  const auto steps = Steps(t);
  const double t0 = f.d.t_event_s, ts = t0 + after, tc = t0 + fault_s;
  for (bool load : f.loads)
    for (const auto& ph : phases)
      for (double r : residuals)
        for (const auto& sp : steps) {
          Draft& c = out->emplace_back();
          Begin(c, f, ph + "_r" + Tag(r) + "_" + StepTag(sp), load, tc + f.d.settle_s);
          c.description = f.name + ": phases " + ph + " to " + Num(r) + " pu for " + Num(fault_s) + " s, setpoint step to " +
                          StepText(sp) + " " + Num(after) + " s after the onset" + (load ? ", RL load" : "");
          c.Fault(t0, ph, r, 0.0);
          c.Setpoint(ts, sp);
          c.Clear(tc, ph);
          c.Window("fault", t0, ts);
          c.Window("step", ts, tc);
          c.Window("post", tc, c.duration_s);
          c.params["phases"] = ph;
          c.params["residual_pu"] = Num(r);
          c.params["fault_s"] = Num(fault_s);
          c.params["step"] = StepText(sp);
        }
}

Defaults ReadDefaults(TableReader& r) {
  Defaults d;
  if (!r.Has("defaults")) return d;
  TableReader t = r.Table("defaults");
  d.p_total_w = t.NumberOr("p_total_w", d.p_total_w, -1e5, 1e5, "W");
  d.q_total_var = t.NumberOr("q_total_var", d.q_total_var, -1e5, 1e5, "var");
  d.t_event_s = t.NumberOr("t_event_s", d.t_event_s, kStartupS + 0.05, 60.0, "s (after the 0.3 s start-up)");
  d.settle_s = t.NumberOr("settle_s", d.settle_s, 0.05, 600.0, "s after the last event");
  d.load_r_ohm = t.NumberOr("load_r_ohm", d.load_r_ohm, 5.0, 100.0, "ohm (Table II: 5-100)");
  d.load_l_h = t.NumberOr("load_l_h", d.load_l_h, 2e-3, 20e-3, "H (Table II: 2-20 mH)");
  t.Finish();
  return d;
}

std::vector<Draft> ReadFamily(TableReader& t, const Defaults& d, const MatrixOptions& opt, Family* f) {
  f->name = t.String("name");
  if (!ValidName(f->name)) t.Fail("name", "\"" + f->name + "\": family names are 1-40 characters of a-z, 0-9 and _");
  f->kind = t.String("kind", {"fault", "double_fault", "frequency_step", "frequency_ramp", "setpoint_step",
                               "setpoint_in_fault"});
  t.StringOr("description", "");
  f->d = d;
  f->d.settle_s = t.NumberOr("settle_s", d.settle_s, 0.05, 600.0, "s after the last event");
  if (t.Has("load")) f->loads = t.BoolArray("load");
  f->initial = PowerSetpoint::Total(t.NumberOr("p_total_w", d.p_total_w, -1e5, 1e5, "W"),
                                             t.NumberOr("q_total_var", d.q_total_var, -1e5, 1e5, "var"));
  std::vector<Draft> out;
  if (f->kind == "fault") GenFault(t, *f, &out);
  if (f->kind == "double_fault") GenDoubleFault(t, *f, &out);
  if (f->kind == "frequency_step") GenFrequencyStep(t, *f, &out);
  if (f->kind == "frequency_ramp") GenFrequencyRamp(t, *f, opt.f_n_hz, &out);
  if (f->kind == "setpoint_step") GenSetpointStep(t, *f, &out);
  if (f->kind == "setpoint_in_fault") GenSetpointInFault(t, *f, &out);
  t.Finish();
  return out;
}

std::string Header(const Draft& c, const Family& f, const std::string& matrix_file) {
  std::ostringstream os;
  os << "# Generated by svoc-envelope from " << matrix_file << " (family " << f.name << ", kind " << f.kind
     << ").\n# Reproduce: svoc-sim -s THIS_FILE --solver exact --controller CONTROLLER\n"
     << "name = \"" << c.name << "\"\ndescription = \"" << c.description << "\"\nduration_s = " << Num(c.duration_s)
     << "\n[load]\nenabled = " << (c.load ? "true" : "false") << "\n";
  if (c.load) os << "r_ohm = " << Num(f.d.load_r_ohm) << "\nl_h = " << Num(f.d.load_l_h) << "\n";
  os << "[initial]\n" << PerPhase(f.initial);
  return os.str();
}

bool ForFamily(const Criterion& c, const std::string& family) {
  return c.families.empty() || std::find(c.families.begin(), c.families.end(), family) != c.families.end();
}

std::string Quoted(const std::string& v) {
  std::string q = "\"";
  for (char ch : v) q += (ch == '"' || ch == '\\') ? std::string("\\") + ch : std::string(1, ch);
  return q + "\"";
}

// A criterion's value as the matrix gave it (strings, numbers, booleans and arrays of those).
std::string Value(const toml::node& n) {
  if (auto v = n.as_string()) return Quoted(v->get());
  if (auto v = n.as_floating_point()) return Num(v->get());
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  std::string out = "[";
  if (auto a = n.as_array())
    for (std::size_t i = 0; i < a->size(); ++i) out += (i ? ", " : "") + Value(*a->get(i));
  return out + "]";
}

// The [acceptance] tables of the criteria that apply to a family, as written in the matrix (keys in
// the matrix's order, without their `families` key).
std::string AcceptanceText(const toml::table* raw, const std::vector<Criterion>& crit, const std::string& family) {
  if (!raw) return "";
  std::ostringstream os;
  for (const Criterion& c : crit) {
    if (!ForFamily(c, family)) continue;
    const toml::table& t = *raw->get(c.name)->as_table();
    std::vector<std::pair<std::pair<std::uint32_t, std::uint32_t>, std::string>> keys;
    for (const auto& [k, v] : t) keys.push_back({{v.source().begin.line, v.source().begin.column}, std::string(k.str())});
    std::sort(keys.begin(), keys.end());
    os << "[acceptance." << c.name << "]\n";
    for (const auto& [pos, k] : keys)
      if (k != "families") os << k << " = " << Value(*t.get(k)) << "\n";
  }
  return os.str();
}

}  // namespace

namespace {

// The matrix whose [acceptance] table this one uses (acceptance_from, relative to this file).
std::string AcceptanceSource(TableReader& r, const std::string& file) {
  if (!r.Has("acceptance_from")) return "";
  if (r.Has("acceptance")) r.Fail("acceptance_from", "give acceptance_from or an [acceptance] table, not both");
  const std::string rel = r.String("acceptance_from");
  const std::filesystem::path p = std::filesystem::path(file).parent_path() / rel;
  if (!std::filesystem::is_regular_file(p)) r.Fail("acceptance_from", "\"" + rel + "\": no such file next to " + file);
  return p.string();
}

Matrix ParseMatrixTable(const toml::table& root, const std::string& file, const MatrixOptions& opt) {
  TableReader r(root, file);
  Matrix m;
  m.file = file;
  m.name = r.String("name");
  if (!ValidName(m.name)) r.Fail("name", "\"" + m.name + "\": matrix names are 1-40 characters of a-z, 0-9 and _");
  m.description = r.StringOr("description", "");
  const Defaults d = ReadDefaults(r);
  std::vector<Criterion> crit;
  const std::string acc_file = AcceptanceSource(r, file);
  const toml::table acc_root = acc_file.empty() ? toml::table{} : config::ParseFile(acc_file);
  const toml::table& acc_src = acc_file.empty() ? root : acc_root;
  TableReader ar(acc_src, acc_file.empty() ? file : acc_file);
  TableReader& owner = acc_file.empty() ? r : ar;
  if (owner.Has("acceptance")) {
    TableReader a = owner.Table("acceptance");
    crit = ParseAcceptance(a, AcceptanceOptions{true});
  }
  std::vector<std::pair<Family, std::vector<Draft>>> fams;
  for (TableReader& t : r.TableArray("family", false)) {
    Family f;
    std::vector<Draft> drafts = ReadFamily(t, d, opt, &f);
    if (std::find(m.families.begin(), m.families.end(), f.name) != m.families.end()) {
      t.Fail("name", "family \"" + f.name + "\" is defined twice");
    }
    m.families.push_back(f.name);
    fams.emplace_back(std::move(f), std::move(drafts));
  }
  r.Finish();
  for (const Criterion& c : crit)
    for (const std::string& fam : c.families)
      if (std::find(m.families.begin(), m.families.end(), fam) == m.families.end()) {
        throw config::ConfigError(c.where + ": acceptance." + c.name + ": families: \"" + fam +
                                  "\" is not a [[family]] of this matrix");
      }
  const toml::table* raw = acc_src["acceptance"].as_table();
  std::set<std::string> names;
  for (auto& [f, drafts] : fams) {
    std::vector<Criterion> own;
    for (const Criterion& c : crit)
      if (ForFamily(c, f.name)) own.push_back(c);
    for (Draft& c : drafts) {
      MatrixCase mc;
      mc.name = c.name;
      mc.family = f.name;
      mc.kind = f.kind;
      mc.params = c.params;
      mc.file = opt.cases_dir + "/" + c.name + ".toml";
      if (!names.insert(c.name).second) {
        throw config::ConfigError(file + ": family " + f.name + ": case " + c.name + " is generated twice (repeated values?)");
      }
      const std::string base = Header(c, f, file) + c.body.str();
      try {
        ValidateAcceptance(ParseScenario(base, mc.file), own);  // errors name the matrix's criterion
      } catch (const config::ConfigError& e) {
        throw config::ConfigError(std::string(e.what()) + " (family " + f.name + ", case " + c.name + ")");
      }
      mc.text = base + AcceptanceText(raw, crit, f.name);
      mc.scenario = ParseScenario(mc.text, mc.file);
      m.cases.push_back(std::move(mc));
    }
  }
  return m;
}

}  // namespace

Matrix ParseMatrix(const std::string& text, const std::string& file, const MatrixOptions& opt) {
  return ParseMatrixTable(config::ParseString(text, file), file, opt);
}

Matrix LoadMatrix(const std::string& path, const MatrixOptions& opt) {
  return ParseMatrixTable(config::ParseFile(path), path, opt);
}

}  // namespace svoc::sim
