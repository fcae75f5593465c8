// One-cycle meters of three phases (P, Q, I and V rms, fundamental phasors and their symmetrical
// components) from samples of v and i: what the simulator's run metrics (rt_app/sim/metrics.hpp) and
// the microgrid's synchronism-check relay (sync_check.hpp) measure with. Plain arrays, no controller.
// NOT real-time safe (allocates its ring buffers at construction; Add() does not allocate).
#pragma once

#include <array>
#include <complex>
#include <cstddef>
#include <vector>

namespace svoc::sim {

using Phasor = std::complex<double>;

// Phase-a symmetrical components (rms phasors, phase a reference, a-b-c order) of one sample.
struct SequenceSample {
  Phasor v_pos, v_neg, i_pos, i_neg;
};

// One-cycle P, Q, I, V rms and fundamental phasors of three phases from samples of v and i. The
// phasors are one-cycle DFTs at the nominal frequency referred to t = 0 (rms):
// X = sqrt2/N * sum x[k] exp(-j 2 pi f_n k Ts); for a steady sinusoid at f_n they are constant.
class CycleMeter {
 public:
  CycleMeter(double ts_s, double f_n_hz);
  void Add(const std::array<double, 3>& v, const std::array<double, 3>& i);
  const std::array<double, 3>& p_w() const { return p_; }
  const std::array<double, 3>& q_var() const { return q_; }
  const std::array<double, 3>& i_rms_a() const { return irms_; }
  const std::array<double, 3>& v_rms_v() const { return vrms_; }
  const std::array<Phasor, 3>& v_phasor() const { return vph_; }
  const std::array<Phasor, 3>& i_phasor() const { return iph_; }
  SequenceSample Sequences() const;  // symmetrical components of the phasors above
  bool full() const { return count_ >= n_; }
  std::size_t samples_per_cycle() const { return n_; }

 private:
  void Resum();
  std::size_t n_, count_ = 0;
  double dv_scale_;                                            // 1 / (2 Ts w_n): central difference to -v(t - T/4)
  std::vector<std::array<double, 3>> v_, pi_, qi_, q1i_, ii_, vi_;  // ring buffers (v: the last 3 samples)
  std::array<double, 3> i_prev_{};
  std::vector<std::array<Phasor, 3>> dv_, di_;                // DFT terms
  std::vector<Phasor> rot_;                                   // exp(-j 2 pi k / N)
  std::array<double, 3> sp_{}, sq_{}, sq2_{}, si_{}, sv_{};
  std::array<Phasor, 3> sdv_{}, sdi_{};
  std::array<double, 3> p_{}, q_{}, irms_{}, vrms_{};
  std::array<Phasor, 3> vph_{}, iph_{};
};

}  // namespace svoc::sim
