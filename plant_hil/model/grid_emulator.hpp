// Programmable three-phase grid emulator source (pure math; the "e_x" of plant_types.hpp).
//
//   e_x(t) = sqrt(2) * A_x(t) * cos(theta_x(t))
//   theta_x(t) = 2*pi * integral(f_x dt) + phi_x(t) + shift_x,   shift = 0, -120 deg, +120 deg (a-b-c)
//
// Per phase, at any instant, any of amplitude A [V rms] (or pu of the nominal), phase offset phi
// (a relative jump in deg) and frequency f [Hz] can be given a new target, reached linearly over
// ramp_s (0 = step at t_now). The phase is continuous through frequency changes: the frequency
// profile (constant, linear ramp, constant) is integrated analytically. A phase jump is a
// discontinuity in phi by construction (ramped linearly if ramp_s > 0).
//
// Voltage(phase, t) may be evaluated at ANY t >= the last Set() time of that phase (the ODE solver
// calls it inside a step). Before that time the current profile is extrapolated backwards with the
// values held at the Set() instant.
//
// Real-time safety: everything except the constructor is noexcept and allocation-free.
#pragma once

#include <array>
#include <optional>

#include "plant_hil/model/plant_types.hpp"

namespace svoc::plant {

struct GridTarget {
  std::optional<double> amplitude_v_rms{};  // new amplitude [V rms], >= 0
  std::optional<double> amplitude_pu{};     // or new amplitude in pu of the nominal (not both)
  std::optional<double> phase_jump_deg{};   // added to the present phase offset [deg]
  std::optional<double> frequency_hz{};     // new frequency [Hz], > 0
  double ramp_s = 0.0;                    // linear ramp duration for all of the above; 0 = step
};

struct GridPhaseStatus {
  double amplitude_v_rms = 0.0;  // A_x(t)
  double frequency_hz = 0.0;     // f_x(t)
  double phase_offset_deg = 0.0; // phi_x(t), accumulated jumps (excludes the a-b-c shift), (-180,180]
  double theta_rad = 0.0;        // total angle theta_x(t), wrapped to [0, 2*pi)
  bool ramping = false;          // any of the three ramps still in progress at t
};

class GridEmulator {
 public:
  GridEmulator(double nominal_v_rms, double nominal_hz);  // nominal values must be > 0 (else throws)

  // Balanced nominal set (A = nominal, f = nominal, phi = 0, theta_a(t0) = 0) anchored at t0_s.
  void ResetToNominal(double t0_s = 0.0) noexcept;

  // Applies `target` to one phase (0..2) at t_now_s. Returns false (and changes nothing) if the phase
  // index or a value is invalid (non-finite, negative amplitude, f <= 0, both amplitude forms, ramp<0).
  bool Set(int phase, const GridTarget& target, double t_now_s) noexcept;
  bool SetAll(const GridTarget& target, double t_now_s) noexcept;

  double Voltage(int phase, double t_s) const noexcept;
  std::array<double, kPhases> Voltages(double t_s) const noexcept;
  GridPhaseStatus Status(int phase, double t_s) const noexcept;

  double nominal_v_rms() const noexcept { return nominal_v_rms_; }
  double nominal_hz() const noexcept { return nominal_hz_; }

 private:
  struct Ramp {  // value v0 before/at t0, linear to v1 over dur, then v1
    double t0 = 0.0, dur = 0.0, v0 = 0.0, v1 = 0.0;
    double At(double t) const noexcept;
    // In progress; the end is taken 1e-9*dur early so that t = t0 + dur (rounded) counts as ended.
    bool Active(double t) const noexcept { return dur > 0.0 && t >= t0 && t - t0 < dur * (1.0 - 1e-9); }
  };
  struct Freq {  // f: f0 until t0, linear to f1 over dur, then f1; theta0 = 2*pi*integral at t0
    double t0 = 0.0, dur = 0.0, f0 = 0.0, f1 = 0.0, theta0_rad = 0.0;
    double F(double t) const noexcept;
    double Theta(double t) const noexcept;  // theta0 + 2*pi*integral_{t0}^{t} f
  };
  struct Phase {
    Ramp amp;      // V rms
    Ramp phi;      // rad
    Freq freq;
    double shift_rad = 0.0;
  };

  double nominal_v_rms_;
  double nominal_hz_;
  std::array<Phase, kPhases> ph_{};
};

}  // namespace svoc::plant
