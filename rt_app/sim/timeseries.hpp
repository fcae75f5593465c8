// The full-rate time series (timeseries.csv) that svoc-sim writes and that svoc-log-report writes
// from an LCM log of a HIL run: one format, one writer, so plots and reports read both alike.
// NOT real-time safe (file I/O).
#pragma once

#include <memory>
#include <string>

#include "rt_app/control/types.hpp"
#include "rt_app/output/output_set.hpp"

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

// Written whole or not at all (output/output_set.hpp): rows go to a temporary file, Close() renames it
// to `path`; destroyed without Close() (an error, an interrupted caller) = nothing at `path`.
// Every write is checked: the constructor, Write() and Close() throw out::WriteError naming the file
// and errno (a full disk, an I/O error).
class TimeseriesWriter {
 public:
  explicit TimeseriesWriter(const std::string& path);
  ~TimeseriesWriter();
  TimeseriesWriter(const TimeseriesWriter&) = delete;
  TimeseriesWriter& operator=(const TimeseriesWriter&) = delete;
  void Write(const TimeseriesRow& r);
  void Close();

 private:
  std::unique_ptr<out::AtomicFile> f_;
};

}  // namespace svoc::sim
