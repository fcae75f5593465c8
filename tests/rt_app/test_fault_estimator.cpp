// Fault detector (hysteresis) and feedback estimator, eqs. (28)-(32).
#include <gtest/gtest.h>

#include "control/fault_detector.hpp"
#include "control/feedback_estimator.hpp"
#include "control/qsg.hpp"
#include "control/sequence.hpp"
#include "test_common.hpp"

namespace svoc::test {
namespace {

using namespace svoc::control;

// Drives phase a's PCC voltage through a QSG into the detector, amplitude (pu) given by `pu(t)`;
// like the controller, the detector starts once the QSG has settled (after 50 ms).
template <class F>
std::vector<std::pair<double, bool>> DriveDetector(F pu, double until_s) {
  const auto p = ShippedParams();
  FaultDetector det(p.fault, p.v_n_rms, kTs);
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
  // 1 pu -> 0.1 pu at 0.2 s -> 0.65 pu (inside the hysteresis band) at 0.4 s -> 1 pu at 1.0 s.
  const auto tr = DriveDetector(
      [](double t) { return t < 0.2 ? 1.0 : (t < 0.4 ? 0.1 : (t < 1.0 ? 0.65 : 1.0)); }, 1.5);
  // Held faulty throughout the band.
  for (const auto& [t, f] : tr) {
    if (t > 0.25 && t < 1.0) {
      ASSERT_TRUE(f) << "released inside the hysteresis band at t=" << t;
    }
  }
  const double t_release = FirstChange(tr, 1.0, false);
  ASSERT_GT(t_release, 1.0);
  // Not before release_s; at most release_s plus the QSG's rise time to 0.8 pu (~10 ms).
  EXPECT_GE(t_release - 1.0, p.fault.release_s);
  EXPECT_LE(t_release - 1.0, p.fault.release_s + 0.015);
}

TEST(FaultDetector, IgnoresATenPercentSagAndAGlitchShorterThanDetectTime) {
  const auto tr = DriveDetector([](double t) { return t > 0.2 && t < 0.6 ? 0.9 : 1.0; }, 0.8);
  EXPECT_LT(FirstChange(tr, 0.0, true), 0.0);
  const auto p = ShippedParams();
  FaultDetector det(p.fault, p.v_n_rms, kTs);
  const double ok = 70.0;
  for (int k = 0; k < 10; ++k) det.Step({0.0, ok, ok});  // 0.5 ms < detect_s = 2 ms
  for (int k = 0; k < 100; ++k) det.Step({ok, ok, ok});
  EXPECT_FALSE(det.faulty()[0]);
  EXPECT_TRUE(det.Step({std::nan(""), ok, ok})[0] == false);  // NaN counts as low, still timed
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
