// Synchronism check across the open grid breaker (an ANSI 25 relay): from the bus voltages and the
// grid-side voltages, sample by sample, the slip frequency, the phase angle and the voltage
// difference, and whether all three are inside the relay's windows.
//   dphi = arg(V+_grid / V+_bus)                     one-cycle DFT positive sequences (CycleMeter)
//   df   = (dphi(t) - dphi(t - T)) / (2 pi T)        unwrapped over one nominal cycle T
//   dV   = max_x |V_grid,x - V_bus,x| / Vn           one-cycle rms per phase, % of nominal
// Valid once a full cycle has been seen on both sides with each side's positive sequence above
// 0.5 pu (a dead side has no phase to compare). NOT real-time safe (the offline simulator's relay).
#pragma once

#include <array>

#include <string>
#include <vector>

#include "rt_app/scenario/scenario.hpp"
#include "plant_hil/playback/cycle_meter.hpp"

namespace svoc::sim {

struct SyncReading {
  bool valid = false;
  double df_hz = 0.0, dphi_deg = 0.0, dv_pct = 0.0;
};

class SyncCheck {
 public:
  SyncCheck(const SyncCheckSpec& spec, double ts_s, double f_n_hz, double v_n_rms);
  void Add(const std::array<double, 3>& v_bus, const std::array<double, 3>& v_grid);
  const SyncReading& reading() const { return r_; }
  // Every window satisfied (and the reading valid).
  bool InWindow() const;
  // "sync check: |df| = 1.502 Hz > 0.100 Hz; |dphi| = 3.1 deg <= 10.0 deg; |dV| = 0.4 % <= 5.0 %".
  std::string Describe() const;

  const SyncCheckSpec& spec() const noexcept { return spec_; }

 private:
  SyncCheckSpec spec_;
  double ts_, v_n_;
  CycleMeter bus_, grid_;
  std::vector<double> ring_;  // unwrapped dphi (rad) of the last cycle
  std::size_t k_ = 0;
  double unwrapped_ = 0.0, last_ = 0.0;
  bool have_last_ = false;
  SyncReading r_;
};

}  // namespace svoc::sim
