// The S-VOC in closed loop with the toy plant (toy_plant.hpp): frequency ride-through on the droop,
// Q* tracking, detection of a shallow sag with a phase jump. The real plant's envelope is exercised by
// the simulator tests; these check the controller's own behaviour quickly and deterministically.
#include <gtest/gtest.h>

#include "rt_app/control/controller.hpp"
#include "rt_app/control/moving_rms.hpp"
#include "tests/support/test_common.hpp"
#include "tests/support/toy_plant.hpp"

namespace svoc::test {
namespace {

struct Loop {
  std::unique_ptr<control::Controller> c;
  ToyPlant plant;
  control::ControllerInputs in;
  control::ControllerOutputs out;
  std::uint64_t k = 0;
  explicit Loop(const control::ControllerParams& p = ShippedParams(), double p_total = 600.0, double q_total = 0.0)
      : c(control::MakeController(control::ControllerKind::kSvoc, p)) {
    c->SetSetpoint(PowerSetpoint::Total(p_total, q_total));
  }
  // Runs `seconds`, calling check(telemetry) after every step.
  template <class F>
  void Run(double seconds, F check) {
    for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(seconds / kTs); ++i, ++k) {
      in = plant.Measure(k);
      c->Step(in, &out);
      plant.Step(out.v_inv_ref_v, out.gates_enabled);
      check(c->telemetry());
    }
  }
  void Run(double seconds) {
    Run(seconds, [](const control::Telemetry&) {});
  }
  const control::Telemetry& tel() const { return c->telemetry(); }
};

TEST(ClosedLoop, AOneHertzStepIsFollowedWithin300msAndPowerSettlesOnTheFivePercentDroop) {
  Loop l(ShippedParams(), 450.0);  // 150 W per phase: the droop's +133 W stays below the rating
  l.Run(0.6);
  l.plant.f_hz = 49.0;  // phase-continuous
  bool flagged = false;
  l.Run(0.3, [&](const control::Telemetry& t) { flagged |= t.faulty[0] || t.faulty[1] || t.faulty[2]; });
  double worst_sync = 0.0;
  l.Run(1.5, [&](const control::Telemetry& t) {
    worst_sync = std::max(worst_sync, std::abs(t.freq_hz - 49.0));
    flagged |= t.faulty[0] || t.faulty[1] || t.faulty[2];
  });
  EXPECT_LE(worst_sync, 0.1);
  EXPECT_FALSE(flagged) << "a balanced frequency step is no fault of particular phases";
  EXPECT_FALSE(l.tel().trip.tripped()) << control::Describe(l.tel().trip);
  // 5 % droop: 1 Hz = 2 % of 50 Hz = 40 % of the 333 VA per-phase rating = +133.3 W.
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(l.tel().p_w[x], 150.0 + 133.3, 5.0) << x;
}

TEST(ClosedLoop, QStarIsTrackedWithinTenVarAndZeroMeansZero) {
  Loop l;
  l.Run(1.5);
  for (int x = 0; x < 3; ++x) EXPECT_LE(std::abs(l.tel().q_var[x]), 10.0) << x;
  l.c->SetSetpoint(PowerSetpoint::Total(600.0, 450.0));  // +150 var per phase
  l.Run(2.0);
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(l.tel().q_var[x], 150.0, 10.0) << x;
  // Without the trim the droop alone leaves the PCC capacitance's offset (the test can fail).
  auto p = ShippedParams();
  p.qtrack.k_q = 0.0;
  Loop off(p);
  off.Run(1.5);
  EXPECT_GT(std::abs(off.tel().q_var[0]), 10.0);
}

// A 2.5 Hz step (to the band edge) drives every phase into its current limit for ~170 ms; Q* = 0 must
// hold within 10 var from 300 ms after the step. Before the Q* trim held during current limiting it
// read ~30 var there: the trim had integrated the limiter's Q (-160 var) and unwound at ~150 ms.
TEST(ClosedLoop, AfterATwoAndAHalfHertzStepQIsBackAtQStarWithin300ms) {
  Loop l;  // 200 W per phase, Q* = 0
  l.Run(1.0);
  l.plant.f_hz = 47.5;
  bool limited = false;
  l.Run(0.3, [&](const control::Telemetry& t) { limited |= t.limiting[0] || t.limiting[1] || t.limiting[2]; });
  EXPECT_TRUE(limited) << "the step is meant to drive the current limiter";
  double worst_q = 0.0;
  l.Run(1.0, [&](const control::Telemetry& t) {
    for (int x = 0; x < 3; ++x) worst_q = std::max(worst_q, std::abs(t.q_var[x]));
  });
  EXPECT_LE(worst_q, 10.0);
  EXPECT_FALSE(l.tel().trip.tripped()) << control::Describe(l.tel().trip);
}

TEST(ClosedLoop, AShallowSagWithAPhaseJumpFlagsOnlyThatPhaseAndTheOthersHoldTheirPower) {
  // Phase a to 0.6 pu, +30 deg: above the amplitude threshold's reach once the loop supports it, but
  // current-limited; the current-deviation criterion flags it.
  Loop l;
  l.Run(0.6);
  l.plant.grid_pu[0] = 0.6;
  l.plant.grid_jump_rad[0] = 30.0 * kPi / 180.0;
  l.Run(0.1);
  bool wrong = false;
  double worst = 0.0;
  l.Run(0.5, [&](const control::Telemetry& t) {
    wrong |= !t.faulty[0] || t.faulty[1] || t.faulty[2];
    worst = std::max({worst, std::abs(t.p_w[1] - 200.0), std::abs(t.p_w[2] - 200.0)});
  });
  EXPECT_FALSE(wrong);
  EXPECT_LE(worst, 0.10 * 200.0);  // +-10 % with a phase jump >= 30 deg
  // Cleared: released, and every phase back at 200 W.
  l.plant.grid_pu[0] = 1.0;
  l.plant.grid_jump_rad[0] = 0.0;
  l.Run(1.0);
  EXPECT_FALSE(l.tel().faulty[0]);
  for (int x = 0; x < 3; ++x) EXPECT_NEAR(l.tel().p_w[x], 200.0, 10.0) << x;
}

TEST(ClosedLoop, BaselineLimitsEachPhasesCurrentInAOnePhaseFault) {
  // Fig. 7: the existing VOC's anti-windup limits the faulty phase's current (one-cycle rms after
  // three cycles within 1.05 Imax, here on the toy plant).
  const auto p = ShippedParams();
  auto c = control::MakeController(control::ControllerKind::kBaseline, p);
  c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  ToyPlant plant;
  control::ControllerInputs in;
  control::ControllerOutputs out;
  std::array<control::MovingRms, 3> rms{control::MovingRms(400), control::MovingRms(400), control::MovingRms(400)};
  double worst = 0.0;
  for (std::uint64_t k = 0; k < static_cast<std::uint64_t>(2.0 / kTs); ++k) {
    plant.grid_pu[0] = static_cast<double>(k) * kTs >= 0.5 ? 0.1 : 1.0;
    in = plant.Measure(k);
    c->Step(in, &out);
    plant.Step(out.v_inv_ref_v, out.gates_enabled);
    for (int x = 0; x < 3; ++x) {
      const double r = rms[x].Step(plant.i_f[x]);
      if (in.t_s >= 0.56) worst = std::max(worst, r);
    }
  }
  EXPECT_LE(worst, 1.05 * p.loop.i_max_rms_a);
  EXPECT_GT(worst, 0.9 * p.loop.i_max_rms_a);  // it is the limit that holds it, not a small current
}

}  // namespace
}  // namespace svoc::test
