// Helpers shared by the N-branch plant tests: unequal test microgrids and an eventful open-loop run.
#pragma once

#include "tests/support/plant_test_util.hpp"

namespace svoc::plant::test {

// Four unequal branches (the first n are used): 1 on the bus, 2 behind a line, 3 on the bus with a
// higher dc link, 4 behind a line; an unbalanced three-phase load and a single-phase (b) load.
inline NetworkParams TestMicrogrid(int n, bool closed) {
  NetworkParams p;
  p.n_branches = n;
  p.branch[1] = BranchParams{3e-3, 0.15, 10e-6, 0.2, 0.5e-3, 100.0, 500.0};
  p.branch[2] = BranchParams{1.5e-3, 0.08, 30e-6, 0.0, 0.0, 110.0, 2000.0};
  p.branch[3] = BranchParams{2.5e-3, 0.12, 15e-6, 0.1, 1e-3, 100.0, 1000.0};
  p.bus_c_f = n == 4 ? 5e-6 : 0.0;
  p.n_loads = 2;
  p.load[0].phase = {LoadParams{true, 20.0, 5e-3}, LoadParams{true, 35.0, 12e-3}, LoadParams{true, 50.0, 8e-3}};
  p.load[1].phase = {LoadParams{false, 15.0, 3e-3}, LoadParams{true, 15.0, 3e-3}, LoadParams{false, 15.0, 3e-3}};
  p.breaker_closed = closed;
  return p;
}

// Branch k's leg phasors: a little more amplitude and less angle per branch, so the inverters
// also exchange a few amperes among themselves.
inline std::array<PhasorSet, kMaxBranches> BranchDrive(double extra_amp_v = 0.0) {
  std::array<PhasorSet, kMaxBranches> u{};
  for (int k = 0; k < kMaxBranches; ++k) u[k] = InverterPhasors(70.0 + 4.0 * k + extra_amp_v, 6.0 - 5.0 * k);
  return u;
}

// One second through every topology change, identical for any MicrogridPlant it drives (events at
// sample instants): amplitude step 0.1 s, grid sag 0.2 s, breaker opens 0.3 s, load steps 0.4 s
// (load 1 phase a connected, load 0 phase b 35 -> 12 ohm and 6 mH), branch 1 clamps 0.5-0.55 s,
// branch 2 (N >= 2) gates off 0.6-0.65 s, grid phase jump while islanded 0.65 s, breaker closes
// out of phase 0.7 s, load 1 phase b disconnects 0.8 s. Interruptions (breaker, load contactor)
// as `how`: at the current zeros, or forced (the same instant for any solver: two solvers can
// place a current zero that falls within their 1e-5 difference of a step boundary in adjacent
// steps, which is a difference in event timing, not in integration).
class EventfulRun {
 public:
  explicit EventfulRun(int n, Interrupt how = Interrupt::kAtCurrentZero) : n_(n), how_(how) {}
  static long Sample(double t) { return std::lround(t / 50e-6); }
  static constexpr long kSamples = 20000;

  NetworkInputs At(MicrogridPlant& plant, long k) const {
    const double t = plant.t_s();
    if (k == Sample(0.2)) plant.grid().Set(0, GridTarget{.amplitude_pu = 0.5}, t);
    if (k == Sample(0.3)) plant.OpenBreaker(how_);
    if (k == Sample(0.4)) {
      plant.SetLoad(1, 0, LoadParams{true, 15.0, 3e-3});
      plant.SetLoad(0, 1, LoadParams{true, 12.0, 6e-3});
    }
    if (k == Sample(0.65)) plant.grid().SetAll(GridTarget{.phase_jump_deg = 40.0}, t);
    if (k == Sample(0.7)) plant.CloseBreaker();
    if (k == Sample(0.8)) plant.SetLoad(1, 1, LoadParams{false, 15.0, 3e-3}, how_);
    std::array<PhasorSet, kMaxBranches> u = BranchDrive(k >= Sample(0.1) ? 4.0 : 0.0);
    if (k >= Sample(0.5) && k < Sample(0.55)) u[0] = InverterPhasors(130.0, 6.0);  // > Vdc/2
    NetworkInputs in = SampledBranches(u, n_, 2.0 * kPi * 50.0, t);
    if (n_ >= 2 && k >= Sample(0.6) && k < Sample(0.65)) in.branch[1].gates_enabled = false;
    return in;
  }

 private:
  int n_;
  Interrupt how_;
};

}  // namespace svoc::plant::test
