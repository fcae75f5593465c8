// Per-phase fault detector with hysteresis in level and time (Fig. 2's "Fault Detector").
// Input: the PCC voltage amplitude of each phase (V peak, from the QSG). A healthy phase becomes
// FAULTY after its amplitude has stayed below detect_pu * sqrt2 Vn for detect_s; a faulty phase
// becomes healthy after its amplitude has stayed above release_pu * sqrt2 Vn for release_s. Between
// the two levels the state holds. Starts with every phase healthy.
// Real-time safe: noexcept, allocation-free.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "control/params.hpp"
#include "control/types.hpp"

namespace svoc::control {

class FaultDetector {
 public:
  FaultDetector() = default;
  FaultDetector(const FaultDetectorParams& p, double v_n_rms, double ts_s) noexcept
      : lo_(p.detect_pu * kSqrt2 * v_n_rms),
        hi_(p.release_pu * kSqrt2 * v_n_rms),
        n_detect_(static_cast<std::uint32_t>(std::lround(p.detect_s / ts_s))),
        n_release_(static_cast<std::uint32_t>(std::lround(p.release_s / ts_s))) {}

  // amplitude_v: per-phase PCC amplitude (V peak). Returns the faulty flags after this sample.
  const std::array<bool, 3>& Step(const std::array<double, 3>& amplitude_v) noexcept {
    for (int x = 0; x < 3; ++x) {
      const bool low = !(amplitude_v[x] >= lo_);  // NaN counts as low: on doubt, faulty
      const bool high = amplitude_v[x] > hi_;
      if (!faulty_[x]) {
        count_[x] = low ? count_[x] + 1 : 0;
        if (count_[x] >= n_detect_) {
          faulty_[x] = true;
          count_[x] = 0;
        }
      } else {
        count_[x] = high ? count_[x] + 1 : 0;
        if (count_[x] >= n_release_) {
          faulty_[x] = false;
          count_[x] = 0;
        }
      }
    }
    return faulty_;
  }

  void Reset() noexcept {
    faulty_ = {false, false, false};
    count_ = {0, 0, 0};
  }
  const std::array<bool, 3>& faulty() const noexcept { return faulty_; }
  int count_faulty() const noexcept { return int(faulty_[0]) + int(faulty_[1]) + int(faulty_[2]); }

 private:
  double lo_ = 0.0, hi_ = 0.0;
  std::uint32_t n_detect_ = 0, n_release_ = 0;
  std::array<bool, 3> faulty_{false, false, false};
  std::array<std::uint32_t, 3> count_{0, 0, 0};
};

}  // namespace svoc::control
