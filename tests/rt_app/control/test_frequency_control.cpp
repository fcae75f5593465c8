// P-f droop, power limit and centre-frequency follower (frequency_control.hpp); the oscillator's
// parameters from its droops (oscillator.hpp, OscillatorFromDroops).
#include <gtest/gtest.h>

#include "rt_app/control/frequency_control.hpp"
#include "rt_app/control/oscillator.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using control::FrequencyControl;
using svoc::PowerSetpoint;

constexpr double kSph = 1000.0 / 3.0;  // per-phase rating of the shipped table, VA

FrequencyControl Make(const control::ControllerParams& p) {
  return FrequencyControl(p.freq, p.osc.k_v * p.osc.k_i / p.osc.c_f, p.v_n_rms, p.f_n_hz, p.s_rated_va / 3.0,
                          p.protection.f_min_hz, p.protection.f_max_hz, kTs);
}

// Feeds a constant oscillator frequency f_hz for `seconds`.
void Follow(FrequencyControl& fc, double f_hz, double seconds, double p_avg = 200.0, bool hold = false) {
  for (int k = 0; k * kTs < seconds; ++k) fc.Update(2 * kPi * f_hz, p_avg, hold);
}

TEST(FrequencyControl, SteadyStateDroopIsTheConfiguredPercentOfNominalPerRatedPower) {
  const auto p = ShippedParams();
  ASSERT_DOUBLE_EQ(p.freq.droop_pct, 5.0);
  for (double f : {49.0, 49.5, 50.5, 51.0}) {
    FrequencyControl fc = Make(p);
    Follow(fc, f, 10 * p.freq.tau_c_s);  // 10 time constants
    EXPECT_NEAR(fc.omega_c() / (2 * kPi), f, 1e-4 * std::abs(f - 50.0));
    // 5 % droop: 2.5 Hz per 100 % of the per-phase rating, i.e. 133.3 W per Hz.
    const PowerSetpoint sp{{100.0, 0.0, -50.0}, {0.0, 0.0, 0.0}};
    const auto pe = fc.EffectiveP(sp);
    const double expect = -(f - 50.0) / (0.05 * 50.0) * kSph;
    for (int x = 0; x < 3; ++x) EXPECT_NEAR(pe[x], sp.p_w[x] + expect, 0.01) << f << " Hz, phase " << x;
  }
}

TEST(FrequencyControl, DroopStopsAtTheRatingMarginButAGivenSetpointIsHonoured) {
  const auto p = ShippedParams();
  FrequencyControl fc = Make(p);
  Follow(fc, 47.5, 10 * p.freq.tau_c_s);  // the droop asks +333 W
  const PowerSetpoint sp{{200.0, 200.0, 200.0}, {0.0, 100.0, -100.0}};
  const auto pe = fc.EffectiveP(sp);
  EXPECT_NEAR(pe[0], p.freq.p_limit_pu * kSph, 1e-9);
  const double headroom = std::sqrt(kSph * kSph - 100.0 * 100.0);  // S_phase^2 - Q*^2
  EXPECT_NEAR(pe[1], p.freq.p_limit_pu * headroom, 1e-9);
  EXPECT_NEAR(pe[2], p.freq.p_limit_pu * headroom, 1e-9);
  // Over-frequency: the droop lowers P, down to the same margin in the other direction.
  FrequencyControl hi = Make(p);
  Follow(hi, 51.5, 10 * p.freq.tau_c_s);
  EXPECT_NEAR(hi.EffectiveP(PowerSetpoint{{-100.0, 0.0, 0.0}, {}})[0], -100.0 - 1.5 / 2.5 * kSph, 0.05);
  EXPECT_NEAR(hi.EffectiveP(PowerSetpoint{{-150.0, 0.0, 0.0}, {}})[0], -p.freq.p_limit_pu * kSph, 1e-9);
  // At nominal frequency a setpoint above the margin (but within the rating) is not cut.
  FrequencyControl nom = Make(p);
  EXPECT_DOUBLE_EQ(nom.EffectiveP(PowerSetpoint{{330.0, -330.0, 0.0}, {}})[0], 330.0);
  EXPECT_DOUBLE_EQ(nom.EffectiveP(PowerSetpoint{{330.0, -330.0, 0.0}, {}})[1], -330.0);
}

TEST(FrequencyControl, HeldCentreDoesNotMoveAndStaysInsideTheProtectionRange) {
  const auto p = ShippedParams();
  FrequencyControl fc = Make(p);
  Follow(fc, 49.0, 1.0, 200.0, /*hold=*/true);
  EXPECT_DOUBLE_EQ(fc.omega_c(), 2 * kPi * 50.0);
  Follow(fc, 60.0, 2.0);
  EXPECT_NEAR(fc.omega_c(), 2 * kPi * p.protection.f_max_hz, 1e-9);
  Follow(fc, 40.0, 2.0);
  EXPECT_NEAR(fc.omega_c(), 2 * kPi * p.protection.f_min_hz, 1e-9);
  EXPECT_NEAR(std::arg(fc.rotation()), fc.omega_c() * kTs, 1e-12);
}

// The oscillator's answer to its own P* ramp and step on a stiff grid: P follows first order at
// r = K/X and omega = omega_c + m_f (P* - P), from a start at P = P* = 0 (as after synchronisation).
// Returns the largest centre-frequency excursion (Hz).
double CentreExcursionForOwnSetpointStep(const control::ControllerParams& p) {
  FrequencyControl fc = Make(p);
  const double k = p.osc.k_v * p.osc.k_i / p.osc.c_f;
  const double m_f = k / (p.v_n_rms * p.v_n_rms), r = k / 0.63;
  double power = 0.0, worst = 0.0;
  for (int i = 0; i < static_cast<int>(1.0 / kTs); ++i) {
    const double t = i * kTs;
    const double p_star = t < 0.5 ? std::min(200.0, 2000.0 * t) : 300.0;  // 2 kW/s ramp, then a step
    const double omega = fc.omega_c() + m_f * (p_star - power);
    fc.Update(omega, p_star, false);
    power += kTs * r * (p_star - power);
    worst = std::max(worst, std::abs(fc.omega_c() / (2 * kPi) - 50.0));
  }
  return worst;
}

TEST(FrequencyControl, ItsOwnSetpointStepDoesNotMoveTheCentreFrequency) {
  const auto p = ShippedParams();
  EXPECT_LT(CentreExcursionForOwnSetpointStep(p), 1e-3);
  // Without the setpoint model the follower answers the step (the overshoot the model removes).
  auto no_model = p;
  no_model.freq.x_grid_ohm = 0.0;
  EXPECT_GT(CentreExcursionForOwnSetpointStep(no_model), 0.02);
}

TEST(FrequencyControl, WithTheIntrinsicDroopTheOscillatorEquationIsThePapers) {
  // droop_pct = sync_droop_pct: omega_c + m_f (P*_eff - P) == omega_n + m_f (P* - P) for any omega_c.
  auto p = ShippedParams();
  p.freq.droop_pct = p.osc.sync_droop_pct;
  p.freq.p_limit_pu = 10.0;
  FrequencyControl fc = Make(p);
  Follow(fc, 49.3, 0.05);  // omega_c somewhere between
  ASSERT_GT(std::abs(fc.omega_c() - 2 * kPi * 50.0), 0.5);
  const double m_f = p.osc.k_v * p.osc.k_i / p.osc.c_f / (p.v_n_rms * p.v_n_rms);
  const PowerSetpoint sp{{200.0, 150.0, 50.0}, {}};
  const auto pe = fc.EffectiveP(sp);
  for (int x = 0; x < 3; ++x) {
    for (double power : {0.0, 180.0, 400.0}) {
      EXPECT_NEAR(fc.omega_c() + m_f * (pe[x] - power), 2 * kPi * 50.0 + m_f * (sp.p_w[x] - power), 1e-9);
    }
  }
}

// Runs one oscillator with the feedback current that carries dP, dQ at its own voltage; returns its
// settled frequency (Hz) and amplitude (V peak).
std::pair<double, double> Droop(const control::OscillatorParams& op, double dp_w, double dq_var) {
  control::HopfOscillator osc(op, 50.0, kW50, kTs);
  for (int k = 0; k < static_cast<int>(2.0 / kTs); ++k) {
    const Complex w = osc.state();
    osc.Step(2.0 * Complex{dp_w, -dq_var} * w / std::norm(w));
  }
  return {osc.omega() / (2 * kPi), std::abs(osc.state())};
}

TEST(OscillatorDroops, ParametersFromDroopsGiveThoseDroops) {
  const auto p = ShippedParams();
  const control::OscillatorParams op = control::OscillatorFromDroops(0.8, 5.0, 1.0, 1.0, 50.0, 50.0, kSph);
  // 10 % of the rating (small signal): 0.08 % of 50 Hz lower, 0.5 % of sqrt2 Vn lower.
  const auto [f_p, a_p] = Droop(op, 0.1 * kSph, 0.0);
  EXPECT_NEAR(50.0 - f_p, 0.1 * 0.008 * 50.0, 0.03 * 0.1 * 0.008 * 50.0);
  const auto [f_q, a_q] = Droop(op, 0.0, 0.1 * kSph);
  const double v_pk = std::sqrt(2.0) * 50.0;
  EXPECT_NEAR(v_pk - a_q, 0.1 * 0.05 * v_pk, 0.03 * 0.1 * 0.05 * v_pk);
  EXPECT_NEAR(f_q, 50.0, 1e-6);
  // The shipped table's values are the paper-tuned K = 19 V/(A s), xi = 5e-3 1/(V^2 s).
  EXPECT_NEAR(p.osc.k_v * p.osc.k_i / p.osc.c_f, 19.0, 0.02);
  EXPECT_NEAR(p.osc.xi, 5.0e-3, 0.01e-3);
}

}  // namespace
}  // namespace svoc::test
