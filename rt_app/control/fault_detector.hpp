// Per-phase fault detector with hysteresis in level and time (Fig. 2's "Fault Detector"; the paper
// leaves its criterion open, docs/CONTROL_DESIGN.md section 5 gives the reasons for this one).
//
// A phase is ABNORMAL in a sample when either
//   (a) its PCC voltage amplitude (V peak, from the QSG) is below detect_pu * sqrt2 Vn, or
//   (b) its current deviation d_x = |i_inv,x - i*_x| (A peak, analytic: the measured current minus
//       the setpoint current of eq. 17, i.e. the phase's own S-VOC feedback error of eq. 18) exceeds
//       the SMALLEST of the three deviations by more than dev_on_pu * I_rated,pk.
// (b) catches what (a) cannot: a shallow sag, a phase jump or a swell that the voltage loop masks at
// the PCC (it holds the PCC voltage by injecting current, so the current shows the fault). Taking the
// excess over the least-deviating phase makes (b) blind to BALANCED deviations (a frequency step, a
// power step, a balanced sag): those are not a fault of particular phases, and no healthy reference
// exists for the estimator to use.
// A healthy phase becomes FAULTY after it has been abnormal for detect_s. A faulty phase becomes
// healthy after its amplitude has stayed above release_pu * sqrt2 Vn AND its excess deviation below
// dev_off_pu * I_rated,pk for release_s. Between the levels the state holds. Starts all healthy.
// NaN counts as abnormal (on doubt, faulty).
// Real-time safe: noexcept, allocation-free.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "rt_app/control/params.hpp"
#include "rt_app/control/types.hpp"

namespace svoc::control {

class FaultDetector {
 public:
  FaultDetector() = default;
  // i_rated_pk_a: the per-phase rated current, A peak (sqrt2 * S_rated / (3 Vn)).
  FaultDetector(const FaultDetectorParams& p, double v_n_rms, double i_rated_pk_a, double ts_s) noexcept
      : lo_(p.detect_pu * kSqrt2 * v_n_rms),
        hi_(p.release_pu * kSqrt2 * v_n_rms),
        dev_on_(p.dev_on_pu * i_rated_pk_a),
        dev_off_(p.dev_off_pu * i_rated_pk_a),
        ratio_(p.dev_ratio),
        n_detect_(static_cast<std::uint32_t>(std::lround(p.detect_s / ts_s))),
        n_release_(static_cast<std::uint32_t>(std::lround(p.release_s / ts_s))) {}

  // amplitude_v: per-phase PCC amplitude (V peak); deviation_a: per-phase |i_inv - i*| (A peak).
  // Returns the faulty flags after this sample.
  const std::array<bool, 3>& Step(const std::array<double, 3>& amplitude_v,
                                  const std::array<double, 3>& deviation_a) noexcept {
    const double d_min = std::min({deviation_a[0], deviation_a[1], deviation_a[2]});
    const double base = ratio_ * d_min;
    for (int x = 0; x < 3; ++x) {
      const bool abnormal = !(amplitude_v[x] >= lo_) || !(deviation_a[x] <= base + dev_on_);  // NaN: abnormal
      const bool normal = amplitude_v[x] > hi_ && deviation_a[x] < base + dev_off_;
      if (!faulty_[x]) {
        count_[x] = abnormal ? count_[x] + 1 : 0;
        if (count_[x] >= n_detect_) {
          faulty_[x] = true;
          count_[x] = 0;
        }
      } else {
        count_[x] = normal ? count_[x] + 1 : 0;
        if (count_[x] >= n_release_) {
          faulty_[x] = false;
          count_[x] = 0;
        }
      }
    }
    return faulty_;
  }
  // Amplitude criterion only (no current information).
  const std::array<bool, 3>& Step(const std::array<double, 3>& amplitude_v) noexcept {
    return Step(amplitude_v, {0.0, 0.0, 0.0});
  }

  void Reset() noexcept {
    faulty_ = {false, false, false};
    count_ = {0, 0, 0};
  }
  const std::array<bool, 3>& faulty() const noexcept { return faulty_; }
  int count_faulty() const noexcept { return int(faulty_[0]) + int(faulty_[1]) + int(faulty_[2]); }

 private:
  double lo_ = 0.0, hi_ = 0.0, dev_on_ = 0.0, dev_off_ = 0.0, ratio_ = 0.0;
  std::uint32_t n_detect_ = 0, n_release_ = 0;
  std::array<bool, 3> faulty_{false, false, false};
  std::array<std::uint32_t, 3> count_{0, 0, 0};
};

}  // namespace svoc::control
