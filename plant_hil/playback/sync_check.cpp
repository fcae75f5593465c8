#include "plant_hil/playback/sync_check.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace svoc::sim {

SyncCheck::SyncCheck(const SyncCheckSpec& spec, double ts_s, double f_n_hz, double v_n_rms)
    : spec_(spec), ts_(ts_s), v_n_(v_n_rms), bus_(ts_s, f_n_hz), grid_(ts_s, f_n_hz),
      ring_(bus_.samples_per_cycle(), 0.0) {}

void SyncCheck::Add(const std::array<double, 3>& v_bus, const std::array<double, 3>& v_grid) {
  const std::array<double, 3> zero{0.0, 0.0, 0.0};
  bus_.Add(v_bus, zero);
  grid_.Add(v_grid, zero);
  const Phasor vb = bus_.Sequences().v_pos, vg = grid_.Sequences().v_pos;
  const bool live = bus_.full() && grid_.full() && std::abs(vb) > 0.5 * v_n_ && std::abs(vg) > 0.5 * v_n_;
  if (!live) {
    have_last_ = false;
    k_ = 0;
    r_ = {};
    return;
  }
  const double dphi = std::arg(vg / vb);
  if (have_last_) {
    double d = dphi - last_;
    if (d > std::numbers::pi) d -= 2.0 * std::numbers::pi;
    if (d < -std::numbers::pi) d += 2.0 * std::numbers::pi;
    unwrapped_ += d;
  } else {
    unwrapped_ = dphi;
  }
  last_ = dphi;
  have_last_ = true;
  const std::size_t n = ring_.size();
  const double old = ring_[k_ % n];
  ring_[k_ % n] = unwrapped_;
  ++k_;
  r_.dphi_deg = dphi * 180.0 / std::numbers::pi;
  double dv = 0.0;
  for (int x = 0; x < 3; ++x) dv = std::max(dv, std::abs(grid_.v_rms_v()[x] - bus_.v_rms_v()[x]));
  r_.dv_pct = 100.0 * dv / v_n_;
  if (k_ > n) {
    r_.df_hz = (unwrapped_ - old) / (2.0 * std::numbers::pi * static_cast<double>(n) * ts_);
    r_.valid = true;
  } else {
    r_.valid = false;
  }
}

bool SyncCheck::InWindow() const {
  return r_.valid && std::abs(r_.df_hz) <= spec_.max_df_hz && std::abs(r_.dphi_deg) <= spec_.max_dphi_deg &&
         r_.dv_pct <= spec_.max_dv_pct;
}

std::string SyncCheck::Describe() const {
  if (!r_.valid) return "sync check: no valid reading (a side below 0.5 pu, or less than two cycles of it)";
  char buf[256];
  auto cmp = [](double v, double lim) { return std::abs(v) <= lim ? "<=" : ">"; };
  std::snprintf(buf, sizeof buf, "sync check: |df| = %.3f Hz %s %.3f Hz; |dphi| = %.1f deg %s %.1f deg; |dV| = %.1f %% %s %.1f %%",
                std::abs(r_.df_hz), cmp(r_.df_hz, spec_.max_df_hz), spec_.max_df_hz, std::abs(r_.dphi_deg),
                cmp(r_.dphi_deg, spec_.max_dphi_deg), spec_.max_dphi_deg, r_.dv_pct, cmp(r_.dv_pct, spec_.max_dv_pct),
                spec_.max_dv_pct);
  return buf;
}

}  // namespace svoc::sim
