// Protection: each trip latches with its cause and value, holds the safe state, and clears only on an
// explicit operator reset; stale / out-of-order measurements; sample gaps.
#include <gtest/gtest.h>

#include "rt_app/control/controller.hpp"
#include "tests/support/test_common.hpp"
#include "tests/support/toy_plant.hpp"

namespace svoc::test {
namespace {

using control::ControllerMode;
using control::TripCause;

// Closed loop with the toy plant; `tamper` may modify the inputs of sample k.
struct Loop {
  std::unique_ptr<control::Controller> c =
      control::MakeController(control::ControllerKind::kSvoc, ShippedParams());
  ToyPlant plant;
  control::ControllerInputs in;
  control::ControllerOutputs out;
  std::uint64_t k = 0;
  Loop() { c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0)); }
  template <class F>
  void Run(double seconds, F tamper) {
    const auto n = static_cast<std::uint64_t>(seconds / kTs);
    for (std::uint64_t i = 0; i < n; ++i, ++k) {
      in = plant.Measure(k);
      tamper(in);
      c->Step(in, &out);
      plant.Step(out.v_inv_ref_v, out.gates_enabled);
    }
  }
  void Run(double seconds) {
    Run(seconds, [](control::ControllerInputs&) {});
  }
  const control::Telemetry& tel() const { return c->telemetry(); }
};

TEST(Protection, OvercurrentTripLatchesUntilOperatorReset) {
  Loop l;
  l.Run(0.5);
  ASSERT_EQ(l.tel().mode, ControllerMode::kRunning);
  const std::uint64_t at = l.k + 10;
  l.Run(0.01, [&](control::ControllerInputs& in) {
    if (in.sample == at) in.i_inv_a[1] = 25.0;  // one sample above oc_trip_a = 21.2 A
  });
  EXPECT_EQ(l.tel().mode, ControllerMode::kTripped);
  EXPECT_EQ(l.tel().trip.cause, TripCause::kOvercurrent);
  EXPECT_EQ(l.tel().trip.phase, 1);
  EXPECT_DOUBLE_EQ(l.tel().trip.value, 25.0);
  EXPECT_EQ(l.tel().trip.sample, at);
  const std::string msg = control::Describe(l.tel().trip);
  EXPECT_NE(msg.find("overcurrent trip: phase b |i_inv| = 25 A > 21.2 A"), std::string::npos) << msg;
  // The condition is gone, but the trip holds: gates off for a whole second.
  for (int i = 0; i < 20000; ++i) {
    l.Run(kTs);
    ASSERT_FALSE(l.out.gates_enabled);
  }
  EXPECT_TRUE(l.c->ResetTrip());
  EXPECT_EQ(l.tel().mode, ControllerMode::kSynchronising);
  EXPECT_FALSE(l.tel().trip.tripped());
  l.Run(0.6);
  EXPECT_EQ(l.tel().mode, ControllerMode::kRunning);
  EXPECT_TRUE(l.out.gates_enabled);
  EXPECT_NEAR(l.tel().p_w[0], 200.0, 10.0);  // back in operation
  EXPECT_FALSE(l.c->ResetTrip());            // nothing to reset
}

TEST(Protection, DcLinkUnderAndOverVoltage) {
  for (double vdc : {120.0, 260.0}) {
    Loop l;
    l.Run(0.2);
    l.Run(0.001, [&](control::ControllerInputs& in) { in.v_dc_v = vdc; });
    EXPECT_EQ(l.tel().trip.cause, vdc < 200 ? TripCause::kDcUndervoltage : TripCause::kDcOvervoltage);
    EXPECT_DOUBLE_EQ(l.tel().trip.value, vdc);
    const std::string msg = control::Describe(l.tel().trip);
    EXPECT_NE(msg.find(vdc < 200 ? "v_dc = 120 V < 150 V" : "v_dc = 260 V > 240 V"), std::string::npos) << msg;
    EXPECT_FALSE(l.out.gates_enabled);
  }
}

TEST(Protection, PccOverVoltageTripsOnlyWhenSustainedForOneCycle) {
  Loop l;
  l.Run(0.5);
  const double t0 = l.in.t_s;
  // 1.5 pu on phase c for 10 ms: the QSG amplitude exceeds 1.3 pu for less than 20 ms: no trip.
  auto over = [&](double until) {
    return [&, until](control::ControllerInputs& in) {
      if (in.t_s - t0 < until) in.v_pcc_v[2] = 1.5 * std::sqrt(2.0) * 50.0 * std::cos(kW50 * in.t_s + 2 * kPi / 3);
    };
  };
  l.Run(0.2, over(0.010));
  EXPECT_FALSE(l.tel().trip.tripped());
  const double t1 = l.in.t_s;
  l.Run(0.2, [&](control::ControllerInputs& in) {
    if (in.t_s - t1 < 0.1) in.v_pcc_v[2] = 1.5 * std::sqrt(2.0) * 50.0 * std::cos(kW50 * in.t_s + 2 * kPi / 3);
  });
  EXPECT_EQ(l.tel().trip.cause, TripCause::kPccOvervoltage);
  EXPECT_EQ(l.tel().trip.phase, 2);
  EXPECT_GT(l.tel().trip.value, 1.3 * std::sqrt(2.0) * 50.0);
}

TEST(Protection, FrequencyOutOfRangeTripsWhenTheGridRunsPastTheBand) {
  Loop l;
  l.Run(0.5);
  ASSERT_FALSE(l.tel().trip.tripped());
  l.plant.f_hz = 53.0;  // phase-continuous step above f_max_hz = 52 Hz: the oscillator follows it out
  l.Run(3.0);
  EXPECT_EQ(l.tel().trip.cause, TripCause::kFrequencyOutOfRange) << control::Describe(l.tel().trip);
  EXPECT_GT(l.tel().trip.value, ShippedParams().protection.f_max_hz);
  EXPECT_DOUBLE_EQ(l.tel().trip.limit, ShippedParams().protection.f_max_hz);
  const std::string msg = control::Describe(l.tel().trip);
  EXPECT_NE(msg.find("frequency out of range trip: oscillator frequency = "), std::string::npos) << msg;
}

TEST(Protection, RideThroughAtTheBandEdgesDoesNotTripAndStaysSynchronised) {
  // 47.5 Hz and 51.5 Hz (the band every grid code requires riding through), phase-continuous steps.
  for (double f : {47.5, 51.5}) {
    Loop l;
    l.Run(0.5);
    l.plant.f_hz = f;
    l.Run(1.0);
    EXPECT_FALSE(l.tel().trip.tripped()) << f << " Hz: " << control::Describe(l.tel().trip);
    EXPECT_NEAR(l.tel().freq_hz, f, 0.1) << f << " Hz";
    EXPECT_NEAR(l.tel().f_grid_hz, f, 0.1) << f << " Hz";
  }
}

TEST(Protection, LossOfSynchronismTripsWhenTheOscillatorSlipsPoles) {
  // The controller before the centre-frequency follower and the virtual feedback (their gains zero):
  // a stiff 0.8 % droop limited to Imax cannot follow a 1 Hz step; it slips poles near 50 Hz while the
  // grid is at 49 Hz, inside the frequency range: only the slip detection can see it.
  control::ControllerParams p = ShippedParams();
  p.freq.x_grid_ohm = 0.0;
  p.freq.tau_c_s = 1e6;
  Loop l;
  l.c = control::MakeController(control::ControllerKind::kSvoc, p);
  l.c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  l.Run(0.5);
  ASSERT_FALSE(l.tel().trip.tripped());
  l.plant.f_hz = 49.0;
  l.Run(3.0);
  EXPECT_EQ(l.tel().trip.cause, TripCause::kLossOfSync) << control::Describe(l.tel().trip);
  EXPECT_GT(l.tel().trip.value, p.protection.slip_cycles);  // one full turn slipped
  EXPECT_NEAR(l.tel().f_grid_hz, 49.0, 0.3);
  const std::string msg = control::Describe(l.tel().trip);
  EXPECT_NE(msg.find("loss of synchronism trip: slip against the grid = "), std::string::npos) << msg;
}

TEST(Protection, GridFrequencyIsMeasuredAndASmallOffsetDoesNotTrip) {
  Loop l;
  l.plant.f_hz = 50.4;  // within the band: the oscillator follows the grid
  l.Run(2.0);
  EXPECT_FALSE(l.tel().trip.tripped()) << control::Describe(l.tel().trip);
  EXPECT_NEAR(l.tel().f_grid_hz, 50.4, 0.02);
  EXPECT_NEAR(l.tel().freq_hz, 50.4, 0.02);
}

TEST(Protection, RepeatedSamplesHoldOutputsThenTripAsStale) {
  Loop l;
  l.Run(0.5);
  const control::ControllerOutputs before = l.out;
  control::ControllerInputs repeat = l.in;  // the last sample again
  for (int i = 0; i < 2; ++i) {
    l.c->Step(repeat, &l.out);
    EXPECT_EQ(l.out.v_inv_ref_v, before.v_inv_ref_v);  // held, not stepped
    EXPECT_TRUE(l.out.gates_enabled);
  }
  EXPECT_FALSE(l.tel().trip.tripped());
  EXPECT_EQ(l.tel().bad_input_samples, 2u);
  l.c->Step(repeat, &l.out);  // third in a row: max_bad_samples = 3
  EXPECT_EQ(l.tel().trip.cause, TripCause::kStaleMeasurements);
  EXPECT_FALSE(l.out.gates_enabled);
}

// The stale trip's text said "consecutive bad = 3 samples > 2 samples" for a limit of 3, and
// "consecutive bad" for a sample counter that jumped back. It says what tripped and the limit as set.
TEST(Protection, TheStaleTripSaysTheLimitAsSetAndWhatTrippedIt) {
  Loop l;
  l.Run(0.5);
  const control::ControllerInputs repeat = l.in;
  for (int i = 0; i < 3; ++i) l.c->Step(repeat, &l.out);
  ASSERT_EQ(l.tel().trip.cause, TripCause::kStaleMeasurements);
  EXPECT_DOUBLE_EQ(l.tel().trip.limit, 3.0) << "max_bad_samples as configured";
  const std::string d = control::Describe(l.tel().trip);
  EXPECT_NE(d.find("consecutive bad samples = 3 samples reached the limit of 3 samples"), std::string::npos) << d;
  control::TripInfo jump;
  jump.cause = TripCause::kStaleMeasurements;
  jump.value = 3000.0;
  jump.limit = 100.0;
  jump.what = "sample counter jump back";
  const std::string j = control::Describe(jump);
  EXPECT_NE(j.find("sample counter jump back = 3000 samples > 100 samples"), std::string::npos) << j;
  EXPECT_EQ(j.find("consecutive"), std::string::npos) << j;
}

// A sender whose counter leaps (one packet with sample 2^63) made lost_samples 9.2e18 and could wrap
// it: the count saturates.
TEST(Protection, LostSamplesSaturateInsteadOfWrapping) {
  Loop l;
  l.Run(0.1);
  control::ControllerInputs far = l.in;
  const std::uint64_t s0 = l.in.sample;
  far.sample = s0 + (std::uint64_t{1} << 63);
  l.c->Step(far, &l.out);
  EXPECT_EQ(l.tel().lost_samples, (std::uint64_t{1} << 63) - 1);
  l.c->Reset();  // a new stream (e.g. after an operator reset): the count carries on
  far.sample = 0;
  l.c->Step(far, &l.out);
  far.sample = UINT64_MAX;  // another gap of 2^64 - 2: the sum would wrap
  l.c->Step(far, &l.out);
  EXPECT_EQ(l.tel().lost_samples, UINT64_MAX) << "saturated, not wrapped";
}

TEST(Protection, OutOfOrderSampleIsNotAppliedAndAGoodOneResetsTheCount) {
  Loop l;
  l.Run(0.5);
  control::ControllerInputs old = l.in;
  old.sample -= 5;
  l.c->Step(old, &l.out);
  l.c->Step(old, &l.out);
  l.Run(0.01);  // fresh samples reset the consecutive count
  l.c->Step(old, &l.out);
  l.c->Step(old, &l.out);
  EXPECT_FALSE(l.tel().trip.tripped());
  EXPECT_EQ(l.tel().bad_input_samples, 4u);
}

TEST(Protection, SampleGapsAreCounted) {
  Loop l;
  l.Run(0.1);
  l.k += 4;  // four samples never arrive
  l.Run(0.1);
  EXPECT_EQ(l.tel().lost_samples, 4u);
  EXPECT_FALSE(l.tel().trip.tripped());
}

TEST(Protection, NormalAndFaultOperationNeverTrip) {
  // The paper's worst cases (one- and two-phase faults at 0.1 pu, and their clearing) on the toy plant.
  Loop l;
  l.Run(0.5);
  l.plant.grid_pu = {0.1, 1.0, 1.0};
  l.Run(1.0);
  l.plant.grid_pu = {1.0, 0.1, 0.1};
  l.Run(1.0);
  l.plant.grid_pu = {1.0, 1.0, 1.0};
  l.Run(1.0);
  EXPECT_FALSE(l.tel().trip.tripped()) << control::Describe(l.tel().trip);
}

}  // namespace
}  // namespace svoc::test
