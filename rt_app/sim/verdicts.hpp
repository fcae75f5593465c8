// Judging a run against its scenario's acceptance criteria (acceptance.hpp), and the run's trips.
// Every criterion is evaluated on the one-cycle series the MetricsAccumulator keeps, at every
// one-cycle value of its window (or on the window mean where the criterion says statistic = "mean"),
// per phase where it applies; the result is one Verdict per criterion x window x phase. A trip the
// scenario did not expect fails the run: if no trip criterion applies, the rule "no_trip" is added.
// The run is ok only if it completed and every judged verdict passed (RunOk).
// NOT real-time safe (post-processing).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "rt_app/control/protection.hpp"
#include "rt_app/scenario/acceptance.hpp"
#include "rt_app/sim/metrics.hpp"

namespace svoc::sim {

// A latched protection trip of the run (control::Telemetry::trip, or a HIL log's status).
struct TripRecord {
  std::string cause;        // control::TripCauseName
  int phase = -1;           // 0..2 where it applies
  double t_s = 0.0;
  std::uint64_t sample = 0;
  double value = 0.0, limit = 0.0;
  std::string detail;       // control::Describe
};
TripRecord MakeTripRecord(const control::TripInfo& t, double ts_s);

struct Verdict {
  std::string criterion, label, check, window, phase;
  double t0_s = 0.0, t1_s = 0.0;
  double value = std::numeric_limits<double>::quiet_NaN();  // NaN: none (never recovered, nothing judged)
  double limit = std::numeric_limits<double>::quiet_NaN();
  std::string op;           // how value is compared with limit: "<=", ">=", ">"; "" for trip checks
  std::string unit;
  bool ok = true;
  bool judged = true;       // false: report_only
  std::size_t n = 0;        // one-cycle values judged
  double t_worst_s = std::numeric_limits<double>::quiet_NaN();
  std::string detail;
};

struct JudgeContext {
  std::string controller;   // control::ControllerKindName
  double i_max_rms_a = 0.0; // Imax of the limiter (criteria given in x Imax)
  double s_rated_va = 0.0;  // three-phase rating (rating checks: S_rated / 3 per phase)
  std::vector<TripRecord> trips;
};

std::vector<Verdict> Judge(const MetricsAccumulator& acc, const JudgeContext& ctx);
// Completed and every judged verdict passed.
bool RunOk(bool completed, const std::vector<Verdict>& verdicts);
// One line per failed judged verdict ("FAIL healthy_p (p_band) phase b fault#1 [0.600, 2.000) s:
// 27.3 % > 5 % at t = 0.812 s").
std::string FailureLine(const Verdict& v);

}  // namespace svoc::sim
