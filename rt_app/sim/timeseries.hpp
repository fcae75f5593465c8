// The full-rate time series (timeseries.csv) that svoc-sim writes and that svoc-log-report writes
// from an LCM log of a HIL run: one format, one writer, so plots and reports read both alike.
// NOT real-time safe (file I/O).
#pragma once

#include <cstdio>
#include <string>

#include "control/types.hpp"

namespace svoc::sim {

struct TimeseriesRow {
  double t_s = 0.0;
  control::Abc v_pcc_v{}, i_inv_a{}, v_grid_v{};
  control::Abc p_w{}, q_var{}, i_rms_a{};     // one-cycle values (metrics.hpp)
  control::Abc p_ref_w{};                      // P* target
  double freq_hz = 0.0;
  control::Abc v_ref_v{};                      // Re(v*_x)
  int limiting = 0, faulty = 0;                // bit x = phase x
  int estimator = 0;
  bool gates = false;
};

class TimeseriesWriter {
 public:
  // Throws config::ConfigError if the file cannot be written.
  explicit TimeseriesWriter(const std::string& path);
  ~TimeseriesWriter();
  TimeseriesWriter(const TimeseriesWriter&) = delete;
  TimeseriesWriter& operator=(const TimeseriesWriter&) = delete;
  void Write(const TimeseriesRow& r);

 private:
  std::FILE* f_ = nullptr;
};

}  // namespace svoc::sim
