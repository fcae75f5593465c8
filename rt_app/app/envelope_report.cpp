#include "rt_app/app/envelope_report.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "rt_app/output/output_set.hpp"

namespace svoc::app {
namespace {

using nlohmann::json;

const char* const kParamColumns[] = {"phases", "residual_pu", "phase_jump_deg", "fault_s",
                                     "frequency_hz", "rocof_hz_s", "load", "step"};
const char* const kRowColumns[] = {"criterion", "label", "check", "window", "t0_s", "t1_s", "phase", "value",
                                   "op", "limit", "unit", "verdict", "n", "t_worst_s", "detail"};

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string Text(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_float()) {
    char b[40];
    std::snprintf(b, sizeof b, "%.6g", v.get<double>());
    return b;
  }
  return v.dump();
}

std::string VerdictWord(const json& v) {
  if (!v.value("judged", true)) return "info";
  if (!v.value("ok", false)) return "FAIL";
  return v.value("n", 0) == 0 && v.value("check", "") != "trip" ? "n/a" : "pass";
}

// The rows of one case: its verdicts, or one "completed" row when it did not complete.
std::vector<json> Rows(const sim::MatrixCase& c, const CaseOutcome& o) {
  std::vector<json> rows;
  json base = {{"case", c.name}, {"family", c.family}, {"kind", c.kind}};
  for (const char* p : kParamColumns) base[p] = c.params.count(p) ? json(c.params.at(p)) : json(nullptr);
  if (!o.received || !o.completed) {
    json r = base;
    r.update({{"criterion", "completed"}, {"check", "completed"}, {"verdict", "FAIL"}, {"ok", false},
              {"judged", true}, {"detail", o.error.empty() ? "the run did not complete" : o.error}});
    rows.push_back(r);
  }
  if (!o.received) return rows;
  for (const json& v : o.metrics["verdicts"]) {
    json r = base;
    r.update(v);
    r["verdict"] = VerdictWord(v);
    rows.push_back(r);
  }
  return rows;
}

std::string CsvText(const std::vector<json>& rows) {
  std::ostringstream os;
  os << "case,family,kind";
  for (const char* p : kParamColumns) os << "," << p;
  for (const char* p : kRowColumns) os << "," << p;
  os << "\n";
  for (const json& r : rows) {
    os << Csv(Text(r["case"])) << "," << Csv(Text(r["family"])) << "," << Csv(Text(r["kind"]));
    for (const char* p : kParamColumns) os << "," << Csv(Text(r.value(p, json(nullptr))));
    for (const char* p : kRowColumns) os << "," << Csv(Text(r.value(p, json(nullptr))));
    os << "\n";
  }
  return os.str();
}

std::string Reproduce(const sim::MatrixCase& c, const EnvelopeInfo& info) {
  return info.reproduce + " -s " + info.out_dir + "/cases/" + c.name + ".toml " + info.reproduce_tail;
}

std::vector<std::string> FailureLines(const CaseOutcome& o) {
  std::vector<std::string> out;
  if (!o.received || !o.completed) out.push_back("did not complete: " + (o.error.empty() ? "see the case" : o.error));
  if (!o.received) return out;
  for (const json& t : o.metrics["trips"]) out.push_back("TRIP at t = " + Text(t["t_s"]) + " s: " + Text(t["detail"]));
  for (const json& v : o.metrics["verdicts"]) {
    if (!v.value("judged", true) || v.value("ok", true)) continue;
    std::string s = "FAIL " + Text(v["criterion"]) + " (" + Text(v["check"]) + ")";
    if (!Text(v["phase"]).empty()) s += " phase " + Text(v["phase"]);
    s += ' ';  // not `" " + Text(...)`: GCC 12 -O3 misreads that insert-at-front as an overlapping memcpy
    s += Text(v["window"]) + ": ";
    s += v["value"].is_null() ? Text(v["detail"]) : Text(v["value"]) + " " + Text(v["unit"]) + " vs limit " +
                                                       Text(v["op"]) + " " + Text(v["limit"]) + " " + Text(v["unit"]);
    out.push_back(s);
  }
  return out;
}

struct Tally {
  std::size_t cases = 0, passed = 0, failed = 0, incomplete = 0;
};

std::string SummaryText(const sim::Matrix& m, const std::vector<sim::MatrixCase>& cases,
                        const std::vector<CaseOutcome>& out, const EnvelopeInfo& info) {
  const EnvelopeCounts n = Count(cases, out);
  std::map<std::string, Tally> fam;
  std::map<std::string, std::pair<std::size_t, std::size_t>> crit;  // criterion -> (cases judged, cases failed)
  std::map<std::string, std::string> labels;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    Tally& t = fam[cases[i].family];
    ++t.cases;
    const CaseOutcome& o = out[i];
    if (!o.received || !o.completed) ++t.incomplete;
    else if (o.ok) ++t.passed;
    else ++t.failed;
    if (!o.received) continue;
    std::map<std::string, bool> failed;
    for (const json& v : o.metrics["verdicts"]) {
      if (!v.value("judged", true)) continue;
      const std::string c = Text(v["criterion"]);
      labels[c] = Text(v["label"]);
      failed[c] = failed[c] || !v.value("ok", true);
    }
    for (const auto& [c, f] : failed) {
      ++crit[c].first;
      if (f) ++crit[c].second;
    }
  }
  std::ostringstream os;
  os << "# Envelope " << m.name << ": " << info.controller << " (" << info.solver << " plant)\n\n"
     << m.description << "\n\nMatrix `" << m.file << "`, parameter table `" << info.config << "`, " << n.cases
     << " cases, " << info.created << ". Formats: scenarios/README.md (\"Test matrices\", \"svoc-envelope "
     << "outputs\"); one row per case x criterion x window x phase in `results.csv` / `results.json`.\n\n"
     << "## Counts\n\n| family | cases | passed | failed | did not complete |\n|---|---|---|---|---|\n"
     << "| **all** | " << n.cases << " | " << n.passed << " | " << n.failed << " | " << n.incomplete << " |\n";
  for (const std::string& f : m.families) {
    const Tally& t = fam[f];
    os << "| " << f << " | " << t.cases << " | " << t.passed << " | " << t.failed << " | " << t.incomplete << " |\n";
  }
  os << "\nPer criterion (cases where it was judged, and failed):\n\n| criterion | what | cases | failed |\n|---|---|---|---|\n";
  for (const auto& [c, v] : crit) os << "| " << c << " | " << labels[c] << " | " << v.first << " | " << v.second << " |\n";
  char speed[512];
  std::snprintf(speed, sizeof speed,
                "\n## Speed\n\n%zu cases in %.1f s with %d worker processes: **%.2f cases/s**; summed case time %.1f s, "
                "in-run parallel efficiency %.2f per worker (summed case time / (workers x elapsed)).",
                n.cases, info.elapsed_s, info.jobs, info.elapsed_s > 0 ? static_cast<double>(n.cases) / info.elapsed_s : 0.0,
                n.case_s, info.elapsed_s > 0 ? n.case_s / (info.jobs * info.elapsed_s) : 0.0);
  os << speed;
  if (info.reference_s > 0) {
    std::snprintf(speed, sizeof speed, " Against single svoc-sim runs of the same cases (%.1f s in series): "
                  "**efficiency %.2f per worker**.", info.reference_s, Efficiency(n, info));
    os << speed;
  }
  os << "\n\n## Figures\n\nHeat maps (residual x phase jump, one panel per phase set, one figure per criterion) and the "
        "table figures of the other families: `plots/` (scripts/envelope_plots.py).\n\n## Failing cases\n\n";
  if (n.failed + n.incomplete == 0) os << "None.\n";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (out[i].received && out[i].completed && out[i].ok) continue;
    os << "### " << cases[i].name << "\n\n" << cases[i].scenario.description << ".\n\n    " << Reproduce(cases[i], info)
       << "\n\n";
    for (const std::string& l : FailureLines(out[i])) os << "- " << l << "\n";
    os << "\n";
  }
  return os.str();
}

}  // namespace

EnvelopeCounts Count(const std::vector<sim::MatrixCase>& cases, const std::vector<CaseOutcome>& out) {
  EnvelopeCounts c;
  c.cases = cases.size();
  for (const CaseOutcome& o : out) {
    c.case_s += o.wall_s;
    if (!o.received || !o.completed) ++c.incomplete;
    else if (o.ok) ++c.passed;
    else ++c.failed;
  }
  return c;
}

double Efficiency(const EnvelopeCounts& c, const EnvelopeInfo& info) {
  const double denom = info.jobs * info.elapsed_s;
  if (denom <= 0) return 0.0;
  return (info.reference_s > 0 ? info.reference_s : c.case_s) / denom;
}

void WriteEnvelopeOutputs(const sim::Matrix& m, const std::vector<sim::MatrixCase>& cases,
                          const std::vector<CaseOutcome>& out, const EnvelopeInfo& info) {
  std::vector<json> rows;
  json jc = json::array();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    for (json& r : Rows(cases[i], out[i])) rows.push_back(std::move(r));
    const CaseOutcome& o = out[i];
    json params = json::object();
    for (const auto& [k, v] : cases[i].params) params[k] = v;
    jc.push_back({{"name", cases[i].name}, {"family", cases[i].family}, {"kind", cases[i].kind},
                  {"params", params}, {"file", info.out_dir + "/cases/" + cases[i].name + ".toml"},
                  {"description", cases[i].scenario.description}, {"completed", o.received && o.completed},
                  {"ok", o.received && o.ok}, {"error", o.error}, {"wall_s", o.wall_s},
                  {"reproduce", Reproduce(cases[i], info)},
                  {"trips", o.received ? o.metrics["trips"] : json::array()},
                  {"events", o.received ? o.metrics["events"] : json::array()},
                  {"failures", FailureLines(o)}});
  }
  const EnvelopeCounts n = Count(cases, out);
  json doc = {{"matrix", m.name}, {"file", m.file}, {"description", m.description}, {"controller", info.controller},
              {"solver", info.solver}, {"config", info.config}, {"created", info.created}, {"families", m.families},
              {"counts", {{"cases", n.cases}, {"passed", n.passed}, {"failed", n.failed}, {"incomplete", n.incomplete}}},
              {"timing", {{"elapsed_s", info.elapsed_s}, {"jobs", info.jobs}, {"case_s", n.case_s},
                          {"cases_per_s", info.elapsed_s > 0 ? static_cast<double>(n.cases) / info.elapsed_s : 0.0},
                          {"efficiency_in_run", info.elapsed_s > 0 ? n.case_s / (info.jobs * info.elapsed_s) : 0.0},
                          {"reference_s", info.reference_s},
                          {"efficiency", info.reference_s > 0 ? json(Efficiency(n, info)) : json(nullptr)}}},
              {"cases", jc}, {"rows", rows}};
  out::WriteWholeFile(info.out_dir + "/results.json", doc.dump(1) + "\n");
  out::WriteWholeFile(info.out_dir + "/results.csv", CsvText(rows));
  out::WriteWholeFile(info.out_dir + "/summary.md", SummaryText(m, cases, out, info));
}

}  // namespace svoc::app
