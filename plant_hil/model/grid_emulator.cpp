#include "plant_hil/model/grid_emulator.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace svoc::plant {
namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;

double Wrap2Pi(double a) noexcept {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  return w;
}
double WrapPi(double a) noexcept {  // (-pi, pi]
  double w = Wrap2Pi(a);
  if (w > std::numbers::pi) w -= kTwoPi;
  return w;
}
}  // namespace

double GridEmulator::Ramp::At(double t) const noexcept {
  if (t < t0 || dur <= 0.0) return t < t0 ? v0 : v1;
  const double s = (t - t0) / dur;
  return s >= 1.0 ? v1 : v0 + (v1 - v0) * s;
}

double GridEmulator::Freq::F(double t) const noexcept {
  if (t < t0) return f0;
  if (dur <= 0.0 || t >= t0 + dur) return f1;
  return f0 + (f1 - f0) * (t - t0) / dur;
}

double GridEmulator::Freq::Theta(double t) const noexcept {
  const double dt = t - t0;
  double integral;
  if (dt < 0.0) {
    integral = f0 * dt;
  } else if (dur <= 0.0) {
    integral = f1 * dt;
  } else if (dt < dur) {
    integral = f0 * dt + (f1 - f0) * dt * dt / (2.0 * dur);
  } else {
    integral = 0.5 * (f0 + f1) * dur + f1 * (dt - dur);
  }
  return theta0_rad + kTwoPi * integral;
}

GridEmulator::GridEmulator(double nominal_v_rms, double nominal_hz)
    : nominal_v_rms_(nominal_v_rms), nominal_hz_(nominal_hz) {
  if (!(std::isfinite(nominal_v_rms) && nominal_v_rms > 0.0 && std::isfinite(nominal_hz) &&
        nominal_hz > 0.0)) {
    throw std::invalid_argument("GridEmulator: nominal voltage and frequency must be finite and > 0");
  }
  ResetToNominal(0.0);
}

void GridEmulator::ResetToNominal(double t0_s) noexcept {
  constexpr std::array<double, kPhases> kShift{0.0, -120.0 * kDeg, 120.0 * kDeg};
  for (int p = 0; p < kPhases; ++p) {
    Phase& x = ph_[p];
    x.amp = Ramp{t0_s, 0.0, nominal_v_rms_, nominal_v_rms_};
    x.phi = Ramp{t0_s, 0.0, 0.0, 0.0};
    x.freq = Freq{t0_s, 0.0, nominal_hz_, nominal_hz_, 0.0};
    x.shift_rad = kShift[p];
  }
}

bool GridEmulator::Set(int phase, const GridTarget& g, double t) noexcept {
  if (phase < 0 || phase >= kPhases || !std::isfinite(t)) return false;
  if (!std::isfinite(g.ramp_s) || g.ramp_s < 0.0) return false;
  if (g.amplitude_v_rms && g.amplitude_pu) return false;
  std::optional<double> amp = g.amplitude_v_rms;
  if (g.amplitude_pu) amp = *g.amplitude_pu * nominal_v_rms_;
  if (amp && !(std::isfinite(*amp) && *amp >= 0.0)) return false;
  if (g.phase_jump_deg && !std::isfinite(*g.phase_jump_deg)) return false;
  if (g.frequency_hz && !(std::isfinite(*g.frequency_hz) && *g.frequency_hz > 0.0)) return false;

  Phase& x = ph_[phase];
  if (amp) x.amp = Ramp{t, g.ramp_s, x.amp.At(t), *amp};
  if (g.phase_jump_deg) {
    const double now = x.phi.At(t);
    // Keep the offset bounded: re-express the present value in (-pi, pi] (no change in cos()).
    const double base = WrapPi(now);
    x.phi = Ramp{t, g.ramp_s, base, base + *g.phase_jump_deg * kDeg};
  }
  if (g.frequency_hz) {
    // Re-anchor at t: theta and f are continuous, so the phase never jumps on a frequency change.
    x.freq = Freq{t, g.ramp_s, x.freq.F(t), *g.frequency_hz, Wrap2Pi(x.freq.Theta(t))};
  }
  return true;
}

bool GridEmulator::SetAll(const GridTarget& target, double t_now_s) noexcept {
  // Validate once on phase a's copy semantics: Set() changes nothing when it fails, and the checks
  // are phase-independent, so either all three succeed or the first fails with nothing changed.
  for (int p = 0; p < kPhases; ++p) {
    if (!Set(p, target, t_now_s)) return false;
  }
  return true;
}

double GridEmulator::Voltage(int phase, double t) const noexcept {
  const Phase& x = ph_[phase];
  return std::numbers::sqrt2 * x.amp.At(t) * std::cos(x.freq.Theta(t) + x.phi.At(t) + x.shift_rad);
}

std::array<double, kPhases> GridEmulator::Voltages(double t) const noexcept {
  return {Voltage(0, t), Voltage(1, t), Voltage(2, t)};
}

GridPhaseStatus GridEmulator::Status(int phase, double t) const noexcept {
  const Phase& x = ph_[phase];
  GridPhaseStatus s;
  s.amplitude_v_rms = x.amp.At(t);
  s.frequency_hz = x.freq.F(t);
  s.phase_offset_deg = WrapPi(x.phi.At(t)) / kDeg;
  s.theta_rad = Wrap2Pi(x.freq.Theta(t) + x.phi.At(t) + x.shift_rad);
  s.ramping = x.amp.Active(t) || x.phi.Active(t) ||
              Ramp{x.freq.t0, x.freq.dur, 0.0, 0.0}.Active(t);
  return s;
}

}  // namespace svoc::plant
