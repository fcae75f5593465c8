#include "model/steady_state.hpp"

#include <cmath>
#include <numbers>

namespace svoc::plant {

PhaseSteadyState SolvePhaseSteadyState(const PlantParams& p, int phase, Phasor u, Phasor e,
                                       double w) {
  const Phasor j(0.0, 1.0);
  const Phasor zf = p.rf_ohm + j * w * p.lf_h;
  const Phasor zg = p.rg_ohm + j * w * p.lg_h;
  const LoadParams& l = p.load[phase];
  const Phasor yl = l.enabled ? 1.0 / (l.r_ohm + j * w * l.l_h) : Phasor(0.0);
  const Phasor v = (u / zf + e / zg) / (1.0 / zf + 1.0 / zg + j * w * p.c_pcc_f() + yl);
  return PhaseSteadyState{(u - v) / zf, v, (e - v) / zg, v * yl};
}

StateVector SteadyStateAt(const PlantParams& p, const PhasorSet& u, const PhasorSet& e, double w,
                          double t) {
  StateVector x;
  const Phasor rot = std::polar(1.0, w * t);
  for (int ph = 0; ph < kPhases; ++ph) {
    const PhaseSteadyState s = SolvePhaseSteadyState(p, ph, u[ph], e[ph], w);
    x(StateIndex(ph, kIf)) = (s.i_f * rot).real();
    x(StateIndex(ph, kVpcc)) = (s.v_pcc * rot).real();
    x(StateIndex(ph, kIg)) = (s.i_g * rot).real();
    x(StateIndex(ph, kIload)) = (s.i_load * rot).real();
  }
  return x;
}

PhasorSet NominalGridPhasors(const PlantParams& p) {
  const double a = std::numbers::sqrt2 * p.grid_v_rms;
  const double d = std::numbers::pi / 180.0;
  return {std::polar(a, 0.0), std::polar(a, -120.0 * d), std::polar(a, 120.0 * d)};
}

Phasor ZohFundamental(Phasor u, double w, double ts) {
  const double x = 0.5 * w * ts;
  const double sinc = x == 0.0 ? 1.0 : std::sin(x) / x;
  return u * sinc * std::polar(1.0, -x);
}

}  // namespace svoc::plant
