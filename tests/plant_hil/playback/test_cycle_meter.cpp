// The one-cycle meter (plant_hil/playback/cycle_meter.hpp) the run metrics and the synchronism check
// measure with.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include "plant_hil/playback/cycle_meter.hpp"

namespace svoc::test {
namespace {

constexpr double kTs = 50e-6, kFn = 50.0, kPi = 3.14159265358979323846;

// The project's power meter off 50 Hz: v = sqrt2 230 V, i = sqrt2 1.38 A in phase (317 W, Q = 0) at
// 47.5 Hz. A T/4 delay fixed at 50 Hz reads P sin(2 pi 47.5 Hz x 0.25 ms) = 23.6 var of Q and a fixed
// 20 ms window a 95 Hz ripple of 5 % of S (16 var); the quadrature by derivative, averaged over two
// windows, leaves Q within 0.3 % of S (1 var). At 50 Hz with the current lagging by 30 deg, Q reads
// S sin 30 deg to the central difference's error (omega Ts)^2 / 6 = 4e-5.
TEST(CycleMeter, ReadsNoReactivePowerFromAnInPhaseCurrentOff50HzAndSSin30DegAt50Hz) {
  const double v_rms = 230.0, i_rms = 317.0 / 230.0, s = v_rms * i_rms;
  struct Case {
    double f_hz, lag_rad, q_expect, tol;
  };
  for (const Case c : {Case{47.5, 0.0, 0.0, 0.003 * s}, Case{51.5, 0.0, 0.0, 0.003 * s},
                       Case{50.0, kPi / 6, s * 0.5, 1e-3 * s}}) {
    sim::CycleMeter meter(kTs, kFn);
    double q_worst = 0.0;
    const auto n = static_cast<std::size_t>(std::llround(0.5 / kTs));
    for (std::size_t k = 0; k < n; ++k) {
      const double w_t = 2 * kPi * c.f_hz * static_cast<double>(k) * kTs;
      std::array<double, 3> v{}, i{};
      for (int x = 0; x < 3; ++x) {
        v[x] = std::sqrt(2.0) * v_rms * std::cos(w_t - 2 * kPi * x / 3);
        i[x] = std::sqrt(2.0) * i_rms * std::cos(w_t - 2 * kPi * x / 3 - c.lag_rad);
      }
      meter.Add(v, i);
      if (static_cast<double>(k) * kTs >= 0.1)  // after two windows
        for (int x = 0; x < 3; ++x) q_worst = std::max(q_worst, std::abs(meter.q_var()[x] - c.q_expect));
    }
    EXPECT_LE(q_worst, c.tol) << "f " << c.f_hz << " Hz, lag " << c.lag_rad << " rad";
  }
}

}  // namespace
}  // namespace svoc::test
