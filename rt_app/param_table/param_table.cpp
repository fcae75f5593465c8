#include "rt_app/param_table/param_table.hpp"

#include <cmath>
#include <optional>
#include <sstream>

#include "rt_app/config/controller_config.hpp"

namespace svoc::app {
namespace {

std::string Seconds(double v) {
  std::ostringstream os;
  os << v << " s";
  return os.str();
}

ParameterTable Load(const toml::table& root, const std::string& file, TableNeeds needs) {
  config::TableReader r(root, file);
  ParameterTable t;
  t.file = file;
  config::TableReader ct = r.Table("controller");
  t.controller = config::LoadControllerParams(ct);
  config::TableReader pt = r.Table("plant");
  t.plant = plant::LoadPlantConfig(pt);
  std::optional<config::TableReader> rt;
  if (needs.rt || r.Has("rt")) {
    rt.emplace(r.Table("rt"));
    t.rt = LoadRtConfig(*rt);
    t.has_rt = true;
  }
  if (needs.hil || r.Has("hil")) {
    config::TableReader ht = r.Table("hil");
    t.hil = LoadHilConfig(ht);
    t.has_hil = true;
  }
  if (needs.security || r.Has("security")) {
    config::TableReader st = r.Table("security");
    t.security = security::LoadSecurityConfig(st);
    t.has_security = true;
  }
  if (r.Has("split")) {
    config::TableReader sp = r.Table("split");
    t.split = LoadSplitConfig(sp);
    t.has_split = true;
  }
  r.Finish();
  // Cross-table checks.
  const double ts_c = t.controller.ts_s, ts_p = t.plant.params.ts_s;
  if (std::abs(ts_p - ts_c) > 1e-9 * ts_c) {
    throw config::ConfigError(pt.Where("ts_s") + ": " + pt.Key("ts_s") + ": " + Seconds(ts_p) + " differs from " +
                              ct.Key("ts_s") + " = " + Seconds(ts_c) + " (" + ct.Where("ts_s") +
                              "): lock-step runs one plant step per controller sample, so both must be the same");
  }
  // The wall-clock loop runs one controller sample per period: another period would run the
  // controller's discrete-time dynamics (designed for ts_s) faster or slower than real time.
  // (svoc-rt --period-ns overrides it on purpose, for timing studies, with a warning.)
  if (rt && t.rt.period_ns != ExpectedPeriodNs(ts_c)) {
    throw config::ConfigError(rt->Where("period_ns") + ": " + rt->Key("period_ns") + ": " + std::to_string(t.rt.period_ns) +
                              " ns differs from " + ct.Key("ts_s") + " = " + Seconds(ts_c) + " (" + ct.Where("ts_s") +
                              "): the wall-clock loop runs one controller sample per period, so it must be " +
                              std::to_string(ExpectedPeriodNs(ts_c)) + " ns");
  }
  return t;
}

}  // namespace

std::int64_t ExpectedPeriodNs(double ts_s) { return std::llround(ts_s * 1e9); }

ParameterTable LoadParameterTable(const std::string& path, TableNeeds needs) {
  return Load(config::ParseFile(path), path, needs);
}

ParameterTable ParseParameterTable(const std::string& text, const std::string& name, TableNeeds needs) {
  return Load(config::ParseString(text, name), name, needs);
}

}  // namespace svoc::app
