// The S-VOC reference generator, eqs. (1)-(22): three Andronov-Hopf oscillators (positive, negative,
// zero sequence) driven by the symmetrical components of the current feedback, giving an independent
// voltage reference per phase.
//
// Per sample (all analytic signals, types.hpp):
//   (11)-(16)  v*_x = w+ a^{-k} + dev(w-) a^{+k} + dev(w0)          (k = 0, 1, 2 for a, b, c)
//              (Re = v*_xd, Im = v*_xq, the lagging orthogonal component; derived from the lagging
//              convention, the paper's printed q-mappings of (11)-(12) are the LEADING ones)
//   (17)       i*_x = 2 (P*_x - j Q*_x) v*_x / |v*_x|^2             (A peak; Re = i*_xd)
//   (18)       i_xf = i_x,fb - i*_x     (i_x,fb: measured, or the estimator's value in a fault)
//   (19)-(22)  c+, c-, c0 = symmetrical components of i_f (sequence.hpp)
//   (1)-(10)   w+ <- Step(c+),  w- <- Step(c-),  w0 <- Step(c0)
// Inputs: feedback currents (A, analytic), setpoints P*_x (W), Q*_x (var) per phase.
// Output: v*_x for the current sample (computed from the state before the update).
// Before Reset() the positive oscillator sits on its limit cycle at phase 0 and the others output 0.
// Real-time safe: noexcept, allocation-free.
#pragma once

#include "rt_app/control/oscillator.hpp"
#include "rt_app/control/sequence.hpp"

namespace svoc::control {

class SvocReference {
 public:
  SvocReference() = default;
  SvocReference(const OscillatorParams& p, double v_n_rms, double omega_n_rad_s, double ts_s) noexcept
      : pos_(p, v_n_rms, omega_n_rad_s, ts_s),
        neg_(p, v_n_rms, omega_n_rad_s, ts_s),
        zero_(p, v_n_rms, omega_n_rad_s, ts_s),
        v_pk_(kSqrt2 * v_n_rms) {
    Reset(Complex{v_pk_, 0.0});
  }

  // Starts the positive oscillator at w_pos (V peak, alpha-beta); negative and zero on their limit
  // cycles with zero output.
  void Reset(Complex w_pos) noexcept {
    pos_.Reset(w_pos);
    neg_.Reset(Complex{v_pk_, 0.0});
    zero_.Reset(Complex{v_pk_, 0.0});
    Update();
  }

  // Centre frequency of all three oscillators (rad/s), rot = e^{j omega_c Ts}.
  void SetCentre(double omega_c, Complex rot) noexcept {
    pos_.SetCentre(omega_c, rot);
    neg_.SetCentre(omega_c, rot);
    zero_.SetCentre(omega_c, rot);
  }

  // Reference currents (17) for the present references.
  AbcZ ReferenceCurrents(const Abc& p_w, const Abc& q_var) const noexcept {
    AbcZ i{};
    for (int x = 0; x < 3; ++x) {
      const double m2 = Norm2(v_ref_[x]);
      i[x] = m2 > 1e-6 ? 2.0 * Complex{p_w[x], -q_var[x]} * v_ref_[x] / m2 : Complex{0.0, 0.0};
    }
    return i;
  }

  // One sample: feedback currents i_fb (analytic, A) and setpoints; advances the oscillators.
  void Step(const AbcZ& i_fb, const Abc& p_w, const Abc& q_var) noexcept {
    const AbcZ i_ref = ReferenceCurrents(p_w, q_var);
    AbcZ i_f{};
    for (int x = 0; x < 3; ++x) i_f[x] = i_fb[x] - i_ref[x];
    feedback_ = SymmetricalComponents(i_f);
    pos_.Step(feedback_.pos);
    neg_.Step(feedback_.neg);
    zero_.Step(feedback_.zero);
    Update();
  }

  const AbcZ& v_ref() const noexcept { return v_ref_; }         // v*_x, analytic, V peak
  const Sequences& v_seq() const noexcept { return v_seq_; }    // oscillator outputs (phase a)
  const Sequences& feedback() const noexcept { return feedback_; }  // c+, c-, c0 of the last step
  double omega() const noexcept { return pos_.omega(); }        // rad/s
  const HopfOscillator& positive() const noexcept { return pos_; }

 private:
  void Update() noexcept {
    v_seq_ = {pos_.state(), neg_.deviation(), zero_.deviation()};
    v_ref_ = FromSequences(v_seq_);
  }

  HopfOscillator pos_, neg_, zero_;
  double v_pk_ = 0.0;
  AbcZ v_ref_{};
  Sequences v_seq_{};
  Sequences feedback_{};
};

}  // namespace svoc::control
