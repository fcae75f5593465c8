// Helpers shared by the plant tests: open-loop sinusoidal drive and phasor extraction.
#pragma once

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "plant_hil/model/steady_state.hpp"
#include "plant_hil/solver/microgrid.hpp"
#include "plant_hil/solver/plant.hpp"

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

// A paper-like open-loop run for either plant (Plant or MicrogridPlant: same grid() API), sample k
// from t = -0.3 s: 0.3 s gates off (pre-roll), then the inverter drives 72 V peak, 80 V from 0.3 s;
// grid phase a sags to 0.1 pu at 0.5 s (the paper's Fig. 11 fault) and clears at 0.8 s; a
// 0.5 Hz frequency ramp at 1.0 s, a 20 deg phase jump at 1.2 s; the leg clamps (130 V command)
// at 1.4-1.45 s and the gates are off again at 1.7-1.8 s. 2 s in all.
struct PaperLikeRun {
  static constexpr long kSamples = 46000;
  static constexpr double kT0 = -0.3;
  template <typename P>
  static void ApplyGridEvents(P& plant, long k) {
    const double t = plant.t_s();
    if (k == 16000) plant.grid().Set(0, GridTarget{.amplitude_pu = 0.1}, t);
    if (k == 22000) plant.grid().Set(0, GridTarget{.amplitude_pu = 1.0}, t);
    if (k == 26000) plant.grid().SetAll(GridTarget{.frequency_hz = 50.5, .ramp_s = 0.1}, t);
    if (k == 30000) plant.grid().Set(2, GridTarget{.phase_jump_deg = 20.0}, t);
  }
  static PlantInputs Inputs(long k, double t) {
    PlantInputs in;
    in.gates_enabled = k >= 6000 && !(k >= 40000 && k < 42000);
    double amp = k >= 12000 ? 80.0 : 72.0;
    if (k >= 34000 && k < 35000) amp = 130.0;
    const double w = 2.0 * kPi * 50.0;
    for (int ph = 0; ph < kPhases; ++ph) in.u_inv_v[ph] = amp * std::cos(w * t + 0.05 - ph * 2.0 * kPi / 3.0);
    return in;
  }
};

// Branch inputs: every branch driven by its own phasor set, sampled at t (ZOH in the plant).
inline NetworkInputs SampledBranches(const std::array<PhasorSet, kMaxBranches>& u, int n, double w,
                                     double t, bool gates = true) {
  NetworkInputs in;
  for (int k = 0; k < n; ++k) in.branch[k] = SampledSinusoid(u[k], w, t, gates);
  return in;
}

}  // namespace svoc::plant::test
