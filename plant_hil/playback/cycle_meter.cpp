#include "plant_hil/playback/cycle_meter.hpp"

#include <algorithm>
#include <cmath>

namespace svoc::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
const Phasor kA = std::polar(1.0, 2.0 * kPi / 3.0);  // the 120 deg operator
}  // namespace

CycleMeter::CycleMeter(double ts_s, double f_n_hz)
    : n_(static_cast<std::size_t>(std::lround(1.0 / (f_n_hz * ts_s)))),
      dv_scale_(1.0 / (2.0 * ts_s * 2.0 * kPi * f_n_hz)),
      v_(3),
      pi_(n_),
      qi_(n_),
      q1i_(n_),
      ii_(n_),
      vi_(n_),
      dv_(n_),
      di_(n_),
      rot_(n_) {
  for (std::size_t k = 0; k < n_; ++k) rot_[k] = std::polar(1.0, -2.0 * kPi * static_cast<double>(k) / static_cast<double>(n_));
}

void CycleMeter::Resum() {
  sp_ = sq_ = si_ = sv_ = sq2_ = {0, 0, 0};
  sdv_ = sdi_ = {};
  for (std::size_t s = 0; s < n_; ++s)
    for (int x = 0; x < 3; ++x) {
      sp_[x] += pi_[s][x];
      sq_[x] += qi_[s][x];
      sq2_[x] += q1i_[s][x];
      si_[x] += ii_[s][x];
      sv_[x] += vi_[s][x];
      sdv_[x] += dv_[s][x];
      sdi_[x] += di_[s][x];
    }
}

void CycleMeter::Add(const std::array<double, 3>& v, const std::array<double, 3>& i) {
  const std::size_t nv = v_.size();
  const std::size_t k = count_;
  v_[k % nv] = v;
  // Q from the quadrature voltage -dv/dt / w (central difference at the previous sample, paired with that
  // sample's current): exactly 90 degrees at any frequency, where a fixed T/4 delay reads part of P as Q off
  // 50 Hz (23 var at 47.5 Hz and 317 W). Its scale uses the nominal w: a Q read off-nominal is off by f/f_n.
  const std::array<double, 3>& v_back2 = v_[(k + nv - 2) % nv];
  const std::size_t slot = k % n_;
  const Phasor rot = rot_[slot];
  const double n = static_cast<double>(std::min(k + 1, n_));
  const double scale = std::sqrt(2.0) / static_cast<double>(n_);
  for (int x = 0; x < 3; ++x) {
    const double pk = v[x] * i[x];
    const double qk = k >= 2 ? -(v[x] - v_back2[x]) * dv_scale_ * i_prev_[x] : 0.0;
    const double ik = i[x] * i[x];
    const double vk = v[x] * v[x];
    const Phasor dvk = v[x] * rot, dik = i[x] * rot;
    if (k >= n_) {
      sp_[x] -= pi_[slot][x];
      sq_[x] -= qi_[slot][x];
      si_[x] -= ii_[slot][x];
      sv_[x] -= vi_[slot][x];
      sdv_[x] -= dv_[slot][x];
      sdi_[x] -= di_[slot][x];
    }
    pi_[slot][x] = pk;
    qi_[slot][x] = qk;
    ii_[slot][x] = ik;
    vi_[slot][x] = vk;
    dv_[slot][x] = dvk;
    di_[slot][x] = dik;
    sp_[x] += pk;
    sq_[x] += qk;
    si_[x] += ik;
    sv_[x] += vk;
    sdv_[x] += dvk;
    sdi_[x] += dik;
    p_[x] = sp_[x] / n;
    // Q: the one-cycle mean of v(t - T/4) i averaged once more over a cycle. Off 50 Hz the fixed 20 ms window
    // leaves a ripple at twice the line frequency of up to |sin(2 pi f/f_n)| / (2 pi f/f_n) of S (5 %: 16 var at
    // 47.5 Hz and 317 VA) in a one-cycle mean; a second mean leaves the square of that (0.3 %).
    const double q1 = sq_[x] / n;
    if (k >= n_) sq2_[x] -= q1i_[slot][x];
    q1i_[slot][x] = q1;
    sq2_[x] += q1;
    q_[x] = sq2_[x] / n;
    irms_[x] = std::sqrt(std::max(si_[x], 0.0) / n);
    vrms_[x] = std::sqrt(std::max(sv_[x], 0.0) / n);
    vph_[x] = sdv_[x] * scale;
    iph_[x] = sdi_[x] * scale;
  }
  i_prev_ = i;
  ++count_;
  // Re-sum exactly once per cycle to stop floating-point drift of the running sums.
  if (count_ % n_ == 0) Resum();
}

SequenceSample CycleMeter::Sequences() const {
  const Phasor a = kA, a2 = kA * kA;
  SequenceSample s;
  s.v_pos = (vph_[0] + a * vph_[1] + a2 * vph_[2]) / 3.0;
  s.v_neg = (vph_[0] + a2 * vph_[1] + a * vph_[2]) / 3.0;
  s.i_pos = (iph_[0] + a * iph_[1] + a2 * iph_[2]) / 3.0;
  s.i_neg = (iph_[0] + a2 * iph_[1] + a * iph_[2]) / 3.0;
  return s;
}

}  // namespace svoc::sim
