// Andronov-Hopf oscillators and the S-VOC reference generator, eqs. (1)-(17), open loop and against a
// quasi-static stiff grid.
#include <gtest/gtest.h>

#include <vector>

#include "rt_app/control/svoc_reference.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using control::HopfOscillator;
using control::SvocReference;

TEST(Oscillator, PositiveSequenceWithoutFeedbackSettlesOnNominalAmplitudeFrequencyAndOrder) {
  const auto p = ShippedParams();
  SvocReference ref(p.osc, p.v_n_rms, kW50, kTs);
  ref.Reset(Complex{5.0, 0.0});  // start far inside the limit cycle
  const control::AbcZ zero{};
  const control::Abc none{0.0, 0.0, 0.0};
  ZeroCrossings za, zb, zc;
  double amp_max = 0.0, amp_min = 1e9;
  const int n = static_cast<int>(2.0 / kTs);
  for (int k = 0; k < n; ++k) {
    const double t = k * kTs;
    const auto& v = ref.v_ref();
    if (t > 1.5) {  // settled: examine the last 0.5 s
      za.Add(t, v[0].real());
      zb.Add(t, v[1].real());
      zc.Add(t, v[2].real());
      for (int x = 0; x < 3; ++x) {
        amp_max = std::max(amp_max, std::abs(v[x].real()));
      }
      amp_min = std::min(amp_min, std::abs(ref.v_seq().pos));
    }
    ref.Step(zero, none, none);
  }
  const double v_pk = std::sqrt(2.0) * p.v_n_rms;
  EXPECT_NEAR(amp_max, v_pk, 0.005 * v_pk);   // peak of the instantaneous waveforms
  EXPECT_NEAR(amp_min, v_pk, 0.005 * v_pk);   // and the oscillator amplitude
  ASSERT_GE(za.times.size(), 20u);
  const double period = (za.times.back() - za.times.front()) / double(za.times.size() - 1);
  EXPECT_NEAR(1.0 / period, 50.0, 0.01);
  // b lags a by 120 deg: b crosses zero T/3 after a (and c 2T/3 after a).
  const double lag_b = std::fmod(zb.times.back() - za.times.back() + 10 * period, period) / period * 360;
  const double lag_c = std::fmod(zc.times.back() - za.times.back() + 10 * period, period) / period * 360;
  EXPECT_NEAR(lag_b, 120.0, 0.5);
  EXPECT_NEAR(lag_c, 240.0, 0.5);
  // No feedback: negative- and zero-sequence outputs stay below 0.1 V.
  EXPECT_LT(std::abs(ref.v_seq().neg), 0.1);
  EXPECT_LT(std::abs(ref.v_seq().zero), 0.1);
}

TEST(Oscillator, NegativeAndZeroOutputsDecayBelowTenthOfAVoltFromAPerturbedStart) {
  const auto p = ShippedParams();
  HopfOscillator osc(p.osc, p.v_n_rms, kW50, kTs);
  osc.Reset(Complex{60.0, 0.0});  // 10.7 V below the limit cycle: output deviation -10.7 V
  EXPECT_GT(std::abs(osc.deviation()), 10.0);
  double worst_late = 0.0;
  for (int k = 0; k < static_cast<int>(1.0 / kTs); ++k) {
    osc.Step(Complex{0.0, 0.0});
    if (k * kTs > 0.3) worst_late = std::max(worst_late, std::abs(osc.deviation()));
  }
  // Amplitude time constant 20 ms: after 0.3 s (15 time constants) well below 0.1 V.
  EXPECT_LT(worst_late, 0.1);
}

// Quasi-static stiff grid: oscillator voltage w (alpha-beta) behind a reactance X to a 50 V grid.
// i = (w - e) / (jX). Per-phase P = 1/2 Re(w conj(i)) for a balanced set.
struct StiffGrid {
  double x_ohm = 2.0 * kPi * 50.0 * 2e-3;
  Complex Current(Complex w, double t) const {
    const Complex e = std::sqrt(2.0) * 50.0 * std::polar(1.0, kW50 * t);
    return (w - e) / Complex{0.0, x_ohm};
  }
};

TEST(Oscillator, PowerStepConvergesWithCounterClockwiseRotation) {
  // The printed (1)-(2) turn clockwise and make a power step diverge. Ours must converge.
  const auto p = ShippedParams();
  HopfOscillator osc(p.osc, p.v_n_rms, kW50, kTs);
  StiffGrid grid;
  double p_ref = 200.0;
  double p_meas = 0.0, f_meas = 0.0;
  for (int k = 0; k < static_cast<int>(2.0 / kTs); ++k) {
    const double t = k * kTs;
    if (t >= 1.0) p_ref = 300.0;
    const Complex w = osc.state();
    const Complex i = grid.Current(w, t);
    const Complex i_ref = 2.0 * Complex{p_ref, 0.0} * w / std::norm(w);  // eq. (17), Q* = 0
    p_meas = 0.5 * (w * std::conj(i)).real();
    osc.Step(i - i_ref);
    f_meas = osc.omega() / (2 * kPi);
    if (t > 0.9 && t < 1.0) {
      EXPECT_NEAR(p_meas, 200.0, 0.02 * 200.0) << "t=" << t;
    }
  }
  EXPECT_NEAR(p_meas, 300.0, 0.02 * 300.0);
  EXPECT_NEAR(f_meas, 50.0, 0.01);  // the grid sets the frequency; droop error returns to zero
}

TEST(Oscillator, ReferenceCurrentsDeliverTheSetpointPower) {
  // eq. (17): with v = v*, 1/2 v conj(i*) = P* + jQ* in every phase (W, var).
  const auto p = ShippedParams();
  SvocReference ref(p.osc, p.v_n_rms, kW50, kTs);
  ref.Reset(std::polar(70.0, 0.3));
  const control::Abc pw{100.0, 200.0, -50.0}, qv{30.0, -40.0, 0.0};
  const auto i = ref.ReferenceCurrents(pw, qv);
  for (int x = 0; x < 3; ++x) {
    const Complex s = 0.5 * ref.v_ref()[x] * std::conj(i[x]);
    EXPECT_NEAR(s.real(), pw[x], 1e-9);
    EXPECT_NEAR(s.imag(), qv[x], 1e-9);
  }
}

}  // namespace
}  // namespace svoc::test
