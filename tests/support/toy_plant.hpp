// A minimal per-phase LCL plant for the controller's own unit tests (zero-allocation run, benchmark):
// inverter leg -> Lf -> PCC capacitor <- Lg <- grid source, semi-implicit Euler with 10 sub-steps.
// The real plant (plant_hil/, SUNDIALS) is what the closed-loop tests use; this one only has to
// exercise every controller mode with physically plausible signals.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "rt_app/control/types.hpp"

namespace svoc::test {

struct ToyPlant {
  double lf = 2e-3, rf = 0.1, c = 40e-6, lg = 2e-3, rg = 0.1, ts = 50e-6;
  std::array<double, 3> i_f{}, v_c{}, i_g{};
  std::array<double, 3> grid_pu{1.0, 1.0, 1.0};
  std::array<double, 3> grid_jump_rad{0.0, 0.0, 0.0};  // per-phase phase jump of the grid source
  double t = 0.0;
  double f_hz = 50.0;

  double theta = 0.0;  // grid angle of phase a, integrated so frequency changes keep it continuous

  // Grid voltage of phase x at the present angle (`time` only selects the sub-step angle offset).
  double Grid(int x, double time) const {
    const double th = theta + 2 * M_PI * f_hz * (time - t);
    return grid_pu[x] * std::sqrt(2.0) * 50.0 * std::cos(th - x * 2 * M_PI / 3 + grid_jump_rad[x]);
  }
  // The controller's measurement of sample k: PCC voltages, inverter currents, grid voltages, 200 V dc.
  control::ControllerInputs Measure(std::uint64_t k) const {
    control::ControllerInputs in;
    in.sample = k;
    in.t_s = static_cast<double>(k) * ts;
    for (int x = 0; x < 3; ++x) {
      in.v_pcc_v[x] = v_c[x];
      in.i_inv_a[x] = i_f[x];
      in.v_grid_v[x] = Grid(x, t);
    }
    in.v_dc_v = 200.0;
    return in;
  }
  void Step(const std::array<double, 3>& u, bool enabled) {
    const int n = 10;
    const double h = ts / n;
    for (int s = 0; s < n; ++s) {
      const double tm = t + s * h;
      for (int x = 0; x < 3; ++x) {
        if (enabled) {
          i_f[x] += h / lf * (u[x] - v_c[x] - rf * i_f[x]);
        } else {
          i_f[x] = 0.0;  // gates off: bridge current blocked (good enough for this fixture)
        }
        i_g[x] += h / lg * (Grid(x, tm) - v_c[x] - rg * i_g[x]);
        v_c[x] += h / c * (i_f[x] + i_g[x]);
      }
    }
    t += ts;
    theta += 2 * M_PI * f_hz * ts;
  }
};

}  // namespace svoc::test
