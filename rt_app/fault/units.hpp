// Parsing of command-line quantities with explicit units ("0.1pu", "5V", "500ms", "30deg", "49.5Hz").
// Every function names the argument and the allowed range/units in its InputError (exit code 2).
#pragma once

#include <initializer_list>
#include <string>
#include <string_view>

namespace svoc::fault {

struct Quantity {
  double value = 0.0;
  std::string unit;  // canonical spelling, one of the allowed units
};

// "<number><unit>" (optional space between); the unit must be one of `units` (aliases: "cycle",
// "cyc" -> "cycles"). Throws InputError naming `arg`.
Quantity ParseQuantity(std::string_view arg, const std::string& text, std::initializer_list<std::string_view> units);

// Residual voltage: pu, V (rms, of `nominal_v_rms`) or % -> pu, checked in [0, 1.2] pu.
double ParseResidualPu(std::string_view arg, const std::string& text, double nominal_v_rms);
// Duration: ms, s or cycles (of `nominal_hz`) -> s, checked in [0, 3600] s (negative is an error).
double ParseDurationS(std::string_view arg, const std::string& text, double nominal_hz);
// Phase jump: deg, checked in [-180, 180].
double ParseAngleDeg(std::string_view arg, const std::string& text);
// Frequency: Hz, checked in [45, 55] (the scenario format's range).
double ParseFrequencyHz(std::string_view arg, const std::string& text);
// Start offset: "now" (0) or "+<duration>" / "<duration>" (ms, s, cycles).
double ParseOffsetS(std::string_view arg, const std::string& text, double nominal_hz);
// Active power (W, kW) and reactive power (var, kvar), checked in [-1e5, 1e5].
double ParsePowerW(std::string_view arg, const std::string& text);
double ParseReactiveVar(std::string_view arg, const std::string& text);

constexpr double kMaxResidualPu = 1.2;

}  // namespace svoc::fault
