// Fault detector (hysteresis) and feedback estimator, eqs. (28)-(32).
#include <gtest/gtest.h>

#include "rt_app/control/fault_detector.hpp"
#include "rt_app/control/feedback_estimator.hpp"
#include "rt_app/control/qsg.hpp"
#include "rt_app/control/sequence.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using namespace svoc::control;

// Drives phase a's PCC voltage through a QSG into the detector, amplitude (pu) given by `pu(t)`;
// like the controller, the detector starts once the QSG has settled (after 50 ms).
template <class F>
std::vector<std::pair<double, bool>> DriveDetector(F pu, double until_s) {
  const auto p = ShippedParams();
  FaultDetector det(p.fault, p.v_n_rms, 9.43, kTs);
  Qsg q(p.qsg.k, p.qsg.k_dc, kTs, kW50, 1.0);
  std::vector<std::pair<double, bool>> trace;
  for (int k = 0; k * kTs <= until_s; ++k) {
    const double t = k * kTs;
    const double v = pu(t) * std::sqrt(2.0) * p.v_n_rms * std::cos(kW50 * t);
    const double amp = std::abs(q.Step(v, kW50));
    if (t < 0.05) continue;  // the controller runs the detector only after its synchronisation time
    trace.emplace_back(t, det.Step({amp, std::sqrt(2.0) * p.v_n_rms, std::sqrt(2.0) * p.v_n_rms})[0]);
  }
  return trace;
}

double FirstChange(const std::vector<std::pair<double, bool>>& tr, double after, bool to) {
  for (const auto& [t, f] : tr)
    if (t >= after && f == to) return t;
  return -1.0;
}

TEST(FaultDetector, FlagsAPhaseDroppedToTenthPuWithinOneCycle) {
  const auto tr = DriveDetector([](double t) { return t < 0.2 ? 1.0 : 0.1; }, 0.4);
  const double t_detect = FirstChange(tr, 0.0, true);  // first flag at all: none before the drop
  ASSERT_GE(t_detect, 0.2);
  EXPECT_LE(t_detect - 0.2, 0.020);
}

TEST(FaultDetector, ReleasesOnlyAboveReleaseLevelAfterReleaseTime) {
  const auto p = ShippedParams();
  // 1 pu -> 0.1 pu at 0.2 s -> inside the hysteresis band at 0.4 s -> 1 pu at 1.0 s.
  const double band = 0.5 * (p.fault.detect_pu + p.fault.release_pu);
  const auto tr = DriveDetector(
      [band](double t) { return t < 0.2 ? 1.0 : (t < 0.4 ? 0.1 : (t < 1.0 ? band : 1.0)); }, 1.5);
  // Held faulty throughout the band.
  for (const auto& [t, f] : tr) {
    if (t > 0.25 && t < 1.0) {
      ASSERT_TRUE(f) << "released inside the hysteresis band at t=" << t;
    }
  }
  const double t_release = FirstChange(tr, 1.0, false);
  ASSERT_GT(t_release, 1.0);
  // Not before release_s; at most release_s plus the QSG's rise time to release_pu (~10 ms).
  EXPECT_GE(t_release - 1.0, p.fault.release_s);
  EXPECT_LE(t_release - 1.0, p.fault.release_s + 0.015);
}

TEST(FaultDetector, IgnoresATenPercentSagAndAGlitchShorterThanDetectTime) {
  const auto tr = DriveDetector([](double t) { return t > 0.2 && t < 0.6 ? 0.9 : 1.0; }, 0.8);
  EXPECT_LT(FirstChange(tr, 0.0, true), 0.0);
  const auto p = ShippedParams();
  FaultDetector det(p.fault, p.v_n_rms, 9.43, kTs);
  const double ok = 70.0;
  for (int k = 0; k < 10; ++k) det.Step({0.0, ok, ok});  // 0.5 ms < detect_s = 2 ms
  for (int k = 0; k < 100; ++k) det.Step({ok, ok, ok});
  EXPECT_FALSE(det.faulty()[0]);
  EXPECT_TRUE(det.Step({std::nan(""), ok, ok})[0] == false);  // NaN counts as low, still timed
}

// Steps the detector n samples with nominal amplitudes and the given current deviations (A peak).
std::array<bool, 3> StepDeviation(FaultDetector& det, std::array<double, 3> dev, int n) {
  const double ok = std::sqrt(2.0) * 50.0;
  std::array<bool, 3> f{};
  for (int k = 0; k < n; ++k) f = det.Step({ok, ok, ok}, dev);
  return f;
}

TEST(FaultDetector, FlagsAPhaseWhoseCurrentDeviatesFromTheOthersAtNominalVoltage) {
  // A shallow sag or a phase jump that the voltage loop masks at the PCC shows in the current.
  const auto p = ShippedParams();
  const double i_rated_pk = std::sqrt(2.0) * 1000.0 / 3.0 / 50.0;  // 9.43 A
  FaultDetector det(p.fault, p.v_n_rms, i_rated_pk, kTs);
  const int n_detect = static_cast<int>(std::lround(p.fault.detect_s / kTs));
  const double small = 0.3, big = 0.3 * 3 + p.fault.dev_on_pu * i_rated_pk + 0.5;  // above the threshold
  EXPECT_FALSE(StepDeviation(det, {big, small, small}, n_detect - 1)[0]);  // not before detect_s
  EXPECT_EQ(StepDeviation(det, {big, small, small}, 1), (std::array<bool, 3>{true, false, false}));
  // Two phases: b and c.
  FaultDetector two(p.fault, p.v_n_rms, i_rated_pk, kTs);
  EXPECT_EQ(StepDeviation(two, {small, big, big + 2.0}, n_detect), (std::array<bool, 3>{false, true, true}));
  // Released once the deviation is back below dev_off for release_s (not before).
  const int n_release = static_cast<int>(std::lround(p.fault.release_s / kTs));
  EXPECT_TRUE(StepDeviation(det, {small, small, small}, n_release - 1)[0]);
  EXPECT_FALSE(StepDeviation(det, {small, small, small}, 1)[0]);
}

TEST(FaultDetector, IgnoresABalancedDeviationSuchAsAFrequencyOrPowerStep) {
  const auto p = ShippedParams();
  FaultDetector det(p.fault, p.v_n_rms, 9.43, kTs);
  // Every phase 10 A off its setpoint current (and unequal by up to 30 %): no phase is the odd one.
  const auto f = StepDeviation(det, {10.0, 8.0, 11.5}, 2000);
  EXPECT_EQ(f, (std::array<bool, 3>{false, false, false}));
  // The same 11.5 A on one phase alone is a fault.
  EXPECT_TRUE(StepDeviation(det, {0.3, 0.3, 11.5}, 2000)[2]);
}

TEST(SynchronisingFeedback, AddsTheStiffSourcePowerOnlyForAnUnremovedVoltageError) {
  const double x = 0.63;
  const Complex y{0.0, -1.0 / x};
  const AbcZ i{Complex{4.0, 0.0}, Complex{-2.0, -3.46}, Complex{-2.0, 3.46}};
  const AbcZ v_ref = FromSequences({Complex{70.7, 0.0}, {}, {}});
  // No voltage error: the measured currents pass unchanged.
  const AbcZ same = SynchronisingFeedback(i, v_ref, v_ref, y);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(same[k], i[k]);
  // The PCC held 20 deg behind v* and at 60 V: the added current carries |v*||v| sin(delta) / (2X)
  // active power (the synchronising torque) per phase.
  const double delta = 20.0 * kPi / 180.0;
  const AbcZ v_pcc = FromSequences({std::polar(60.0, -delta), {}, {}});
  const AbcZ fb = SynchronisingFeedback(i, v_ref, v_pcc, y);
  for (int k = 0; k < 3; ++k) {
    const double p_added = 0.5 * (v_ref[k] * std::conj(fb[k] - i[k])).real();
    EXPECT_NEAR(p_added, 70.7 * 60.0 * std::sin(delta) / (2 * x), 1e-9) << k;
  }
}

// A balanced set of currents (analytic, A peak) in a-b-c order.
AbcZ Balanced(Complex ia) { return FromSequences({ia, {}, {}}); }

TEST(FeedbackEstimator, OneFaultyPhaseIsMinusSumOfHealthy) {
  const AbcZ truth = Balanced(std::polar(4.0, 0.2));
  for (int i = 0; i < 3; ++i) {
    AbcZ meas = truth;
    meas[i] = std::polar(14.1, -1.3);  // the faulty phase's (limited) current
    std::array<bool, 3> faulty{false, false, false};
    faulty[i] = true;
    const auto est = EstimateFeedback(meas, faulty);
    EXPECT_EQ(est.mode, EstimatorMode::kOnePhase);
    // (29) exactly, and for a balanced healthy pair it recovers the balanced value.
    EXPECT_NEAR(std::abs(est.i[i] + meas[(i + 1) % 3] + meas[(i + 2) % 3]), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(est.i[i] - truth[i]), 0.0, 1e-12);
    for (int j = 0; j < 3; ++j) {
      if (j != i) {
        EXPECT_EQ(est.i[j], meas[j]);
      }
    }
  }
}

TEST(FeedbackEstimator, TwoFaultyPhasesAreTheHealthyPhaseRotatedBy120And240Degrees) {
  const AbcZ truth = Balanced(std::polar(4.0, -0.7));
  for (int k = 0; k < 3; ++k) {
    AbcZ meas{std::polar(14.1, 1.0), std::polar(14.1, 2.0), std::polar(14.1, 3.0)};
    meas[k] = truth[k];
    std::array<bool, 3> faulty{true, true, true};
    faulty[k] = false;
    const auto est = EstimateFeedback(meas, faulty);
    EXPECT_EQ(est.mode, EstimatorMode::kTwoPhase);
    EXPECT_EQ(est.i[k], meas[k]);
    // (30)-(31): i_(k+n) = i_k at -n*120 deg.
    for (int n = 1; n <= 2; ++n) {
      const Complex expect = meas[k] * std::polar(1.0, -n * 2 * kPi / 3);
      EXPECT_NEAR(std::abs(est.i[(k + n) % 3] - expect), 0.0, 1e-12);
      EXPECT_NEAR(std::abs(est.i[(k + n) % 3] - truth[(k + n) % 3]), 0.0, 1e-12);
    }
  }
}

TEST(FeedbackEstimator, NoFaultAndAllFaultyPassTheMeasurementThrough) {
  const AbcZ meas{Complex{1, 2}, Complex{3, 4}, Complex{5, 6}};
  const auto none = EstimateFeedback(meas, {false, false, false});
  const auto all = EstimateFeedback(meas, {true, true, true});
  EXPECT_EQ(none.mode, EstimatorMode::kOff);
  EXPECT_EQ(all.mode, EstimatorMode::kAllFaulty);
  for (int x = 0; x < 3; ++x) {
    EXPECT_EQ(none.i[x], meas[x]);
    EXPECT_EQ(all.i[x], meas[x]);
  }
}

}  // namespace
}  // namespace svoc::test
