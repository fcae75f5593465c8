#include "rt_app/fault/units.hpp"

#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>

#include "rt_app/fault/errors.hpp"

namespace svoc::fault {
namespace {

std::string Join(std::initializer_list<std::string_view> units) {
  std::string s;
  for (auto u : units) {
    if (!s.empty()) s += ", ";
    s += u;
  }
  return s;
}

[[noreturn]] void Fail(std::string_view arg, const std::string& text, const std::string& problem) {
  throw InputError("argument " + std::string(arg) + ": \"" + text + "\": " + problem);
}

std::string Num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void CheckRange(std::string_view arg, const std::string& text, double v, double lo, double hi,
                const std::string& unit) {
  if (!(v >= lo && v <= hi)) {
    Fail(arg, text, "out of range: " + Num(v) + " " + unit + " (allowed [" + Num(lo) + ", " + Num(hi) + "] " +
                        unit + ")");
  }
}

}  // namespace

Quantity ParseQuantity(std::string_view arg, const std::string& text, std::initializer_list<std::string_view> units) {
  static const std::regex re(R"(^\s*([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z%]*)\s*$)");
  std::smatch m;
  if (!std::regex_match(text, m, re)) {
    Fail(arg, text, "not a number with a unit (expected e.g. 1.5" + std::string(*units.begin()) +
                        "; units: " + Join(units) + ")");
  }
  std::string unit = m[2].str();
  if (unit.empty()) Fail(arg, text, "no unit (units are explicit; allowed: " + Join(units) + ")");
  if (unit == "cycle" || unit == "cyc") unit = "cycles";
  bool ok = false;
  for (auto u : units) ok = ok || (u == unit);
  if (!ok) Fail(arg, text, "unknown unit \"" + unit + "\" (allowed: " + Join(units) + ")");
  const double v = std::strtod(m[1].str().c_str(), nullptr);
  if (!std::isfinite(v)) Fail(arg, text, "not a finite number");
  return {v, unit};
}

double ParseResidualPu(std::string_view arg, const std::string& text, double nominal_v_rms) {
  const Quantity q = ParseQuantity(arg, text, {"pu", "V", "%"});
  double pu = q.value;
  if (q.unit == "V") pu = q.value / nominal_v_rms;
  if (q.unit == "%") pu = q.value / 100.0;
  if (!(pu >= 0.0 && pu <= kMaxResidualPu)) {
    Fail(arg, text, "residual out of range: " + Num(pu) + " pu (allowed [0, 1.2] pu = [0, " +
                        Num(kMaxResidualPu * nominal_v_rms) + "] V = [0, 120] %)");
  }
  return pu;
}

double ParseDurationS(std::string_view arg, const std::string& text, double nominal_hz) {
  const Quantity q = ParseQuantity(arg, text, {"ms", "s", "cycles"});
  double s = q.value;
  if (q.unit == "ms") s = q.value * 1e-3;
  if (q.unit == "cycles") s = q.value / nominal_hz;
  if (s < 0.0) Fail(arg, text, "negative duration (allowed [0, 3600] s)");
  CheckRange(arg, text, s, 0.0, 3600.0, "s");
  return s;
}

double ParseAngleDeg(std::string_view arg, const std::string& text) {
  const Quantity q = ParseQuantity(arg, text, {"deg"});
  CheckRange(arg, text, q.value, -180.0, 180.0, "deg");
  return q.value;
}

double ParseFrequencyHz(std::string_view arg, const std::string& text) {
  const Quantity q = ParseQuantity(arg, text, {"Hz"});
  CheckRange(arg, text, q.value, 45.0, 55.0, "Hz");
  return q.value;
}

double ParseOffsetS(std::string_view arg, const std::string& text, double nominal_hz) {
  if (text == "now") return 0.0;
  if (!text.empty() && text[0] == '-') Fail(arg, text, "negative start offset (give now or +<duration>)");
  if (text.empty() || text[0] != '+') return ParseDurationS(arg, text, nominal_hz);
  try {
    return ParseDurationS(arg, text.substr(1), nominal_hz);
  } catch (const InputError& e) {
    // The message quotes the text as given ("+20msHz"), not without its sign.
    std::string m = e.what();
    const std::size_t at = ("argument " + std::string(arg) + ": \"").size();
    throw InputError(m.insert(at, "+"));
  }
}

double ParsePowerW(std::string_view arg, const std::string& text) {
  const Quantity q = ParseQuantity(arg, text, {"W", "kW"});
  const double w = q.unit == "kW" ? q.value * 1e3 : q.value;
  CheckRange(arg, text, w, -1e5, 1e5, "W");
  return w;
}

double ParseReactiveVar(std::string_view arg, const std::string& text) {
  const Quantity q = ParseQuantity(arg, text, {"var", "kvar"});
  const double v = q.unit == "kvar" ? q.value * 1e3 : q.value;
  CheckRange(arg, text, v, -1e5, 1e5, "var");
  return v;
}

}  // namespace svoc::fault
