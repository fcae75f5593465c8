// Helpers shared by the plant tests: open-loop sinusoidal drive and phasor extraction.
#pragma once

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "model/steady_state.hpp"
#include "solver/plant.hpp"

namespace svoc::plant::test {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;
inline double Omega(const PlantParams& p) { return 2.0 * kPi * p.grid_hz; }

// Balanced inverter phasors: amplitude_v peak at angle_deg relative to each grid phase.
inline PhasorSet InverterPhasors(double amplitude_v, double angle_deg) {
  return {std::polar(amplitude_v, angle_deg * kDeg), std::polar(amplitude_v, (angle_deg - 120.0) * kDeg),
          std::polar(amplitude_v, (angle_deg + 120.0) * kDeg)};
}

// Leg commands u_x(t_k) = Re(U_x exp(j w t_k)) sampled at the step start (held by the plant: ZOH).
inline PlantInputs SampledSinusoid(const PhasorSet& u, double w, double t, bool gates = true) {
  PlantInputs in;
  const std::complex<double> rot = std::polar(1.0, w * t);
  for (int ph = 0; ph < kPhases; ++ph) in.u_inv_v[ph] = (u[ph] * rot).real();
  in.gates_enabled = gates;
  return in;
}

// Fundamental phasor (peak) of samples x_k taken at t_k = t0 + k*ts over exactly one period.
inline std::complex<double> Fundamental(const std::vector<double>& x, double t0, double ts, double w) {
  std::complex<double> acc = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    acc += x[k] * std::polar(1.0, -w * (t0 + static_cast<double>(k) * ts));
  }
  return 2.0 * acc / static_cast<double>(x.size());
}

}  // namespace svoc::plant::test
