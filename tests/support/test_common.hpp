// Helpers shared by the controller tests: the shipped parameter table, phasor signals, and a small
// quasi-static grid model. Not part of the product.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "rt_app/config/controller_config.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::test {

using control::Complex;
inline constexpr double kPi = control::kPi;
inline constexpr double kW50 = 2.0 * kPi * 50.0;
inline constexpr double kTs = 50e-6;

inline std::string ConfigPath() { return std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml"; }
inline control::ControllerParams ShippedParams() {
  return config::LoadControllerParamsFromFile(ConfigPath());
}

// Instantaneous value of a phasor (peak, analytic convention) at time t, frequency w.
inline double Inst(Complex phasor, double w, double t) { return (phasor * std::polar(1.0, w * t)).real(); }

inline double WrapDeg(double deg) {
  while (deg > 180.0) deg -= 360.0;
  while (deg <= -180.0) deg += 360.0;
  return deg;
}

// Rising zero crossings of a sampled signal, linearly interpolated (s).
struct ZeroCrossings {
  double last_v = 0.0;
  bool has_last = false;
  std::vector<double> times;
  void Add(double t, double v) {
    if (has_last && last_v < 0.0 && v >= 0.0) times.push_back(t - kTs * v / (v - last_v));
    last_v = v;
    has_last = true;
  }
};

}  // namespace svoc::test
