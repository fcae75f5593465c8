// Moving rms over a fixed window of N samples (one nominal cycle in the baseline's per-phase current
// limiter, controller.cpp). Step(x) adds one sample and returns sqrt(mean(x^2)) over the last N (over
// the samples seen so far before N have arrived; 0 before the first). The running sum is re-summed
// exactly once per window so rounding cannot drift. N <= kMaxN (the buffer is a member: no heap).
// Real-time safe: Step() is noexcept, allocation-free, O(1) (O(N) once per window).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace svoc::control {

class MovingRms {
 public:
  static constexpr std::size_t kMaxN = 1024;  // 51 ms at 20 kHz: one cycle down to 19.5 Hz

  MovingRms() = default;
  explicit MovingRms(std::size_t n) noexcept : n_(std::clamp<std::size_t>(n, 1, kMaxN)) {}

  double Step(double x) noexcept {
    const double x2 = x * x;
    sum_ += x2 - buf_[head_];
    buf_[head_] = x2;
    head_ = head_ + 1 == n_ ? 0 : head_ + 1;
    if (count_ < n_) ++count_;
    if (head_ == 0) {  // once per window: exact re-sum
      sum_ = 0.0;
      for (std::size_t k = 0; k < n_; ++k) sum_ += buf_[k];
    }
    return std::sqrt(std::max(sum_, 0.0) / static_cast<double>(count_));
  }
  void Reset() noexcept {
    buf_.fill(0.0);
    sum_ = 0.0;
    head_ = count_ = 0;
  }
  std::size_t window() const noexcept { return n_; }

 private:
  std::size_t n_ = 1, head_ = 0, count_ = 0;
  double sum_ = 0.0;
  std::array<double, kMaxN> buf_{};
};

}  // namespace svoc::control
