#include "rt_app/fault/bench.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/fault/errors.hpp"

namespace svoc::fault {

Bench LoadBench(const std::string& path) {
  const toml::table root = config::ParseFile(path);
  config::TableReader r(root, path);
  Bench b;
  {
    config::TableReader t = r.Table("target");
    b.target.kind = t.String("kind", {"scpi-tcp", "scpi-serial"});
    b.target.host = t.StringOr("host", b.target.host);
    b.target.port = static_cast<int>(t.IntegerOr("port", 5025, 1, 65535));
    b.target.device = t.StringOr("device", b.target.device);
    b.target.baud = static_cast<int>(t.IntegerOr("baud", 9600, 1200, 921600));
    b.target.profile = t.String("profile");
    b.target.nominal_v_rms = t.Number("nominal_v_rms", 1.0, 1000.0, "V rms");
    b.target.nominal_hz = t.Number("nominal_hz", 45.0, 65.0, "Hz");
    b.target.timeout_s = t.NumberOr("timeout_s", 2.0, 0.05, 60.0, "s");
    t.Finish();
  }
  {
    config::TableReader t = r.Table("limits");
    BenchLimits& l = b.limits;
    l.file = path;
    l.min_residual_pu = t.Number("min_residual_pu", 0.0, 1.2, "pu");
    l.max_residual_pu = t.Number("max_residual_pu", l.min_residual_pu, 1.2, "pu (>= min_residual_pu)");
    l.max_duration_s = t.Number("max_duration_s", 0.001, 3600.0, "s");
    l.allow_open_ended = t.Bool("allow_open_ended");
    l.max_events_per_minute = static_cast<int>(t.Integer("max_events_per_minute", 1, 10000));
    l.max_frequency_step_hz = t.Number("max_frequency_step_hz", 0.0, 10.0, "Hz");
    l.history_file = t.StringOr("history_file", "");
    if (l.history_file.empty()) {
      const char* state = std::getenv("XDG_STATE_HOME");
      const char* home = std::getenv("HOME");
      l.history_file = state && *state ? std::string(state) + "/svoc-fault/history"
                       : home && *home ? std::string(home) + "/.local/state/svoc-fault/history"
                                       : "/tmp/svoc-fault-history";
    }
    if (!t.Has("allowed_phases")) t.Fail("allowed_phases", "missing (e.g. [\"a\", \"bc\", \"abc\"])");
    const toml::array* arr = root["limits"]["allowed_phases"].as_array();
    if (!arr || arr->empty()) t.Fail("allowed_phases", "must be a non-empty array of phase sets");
    for (const toml::node& n : *arr) {
      std::array<bool, 3> p{};
      const auto* s = n.as_string();
      if (!s || !sim::ParsePhases(s->get(), &p)) {
        t.Fail("allowed_phases", "each entry must be one of \"a\", \"b\", \"c\", \"ab\", \"bc\", \"ca\", \"abc\"");
      }
      l.allowed_phases.push_back(p);
    }
    // TableReader has no string-array reader, so its Finish() would reject allowed_phases: check the
    // keys of [limits] here instead (misspelt keys are still errors).
    static const char* kKeys[] = {"min_residual_pu", "max_residual_pu", "max_duration_s", "allow_open_ended",
                                  "max_events_per_minute", "max_frequency_step_hz", "allowed_phases", "history_file"};
    for (const auto& [k, v] : *root["limits"].as_table()) {
      const std::string_view key = k.str();  // clang 14 cannot capture a structured binding
      if (std::find_if(std::begin(kKeys), std::end(kKeys), [&](const char* s) { return key == s; }) ==
          std::end(kKeys)) {
        t.Fail(k.str(), "unknown key (allowed: min_residual_pu, max_residual_pu, max_duration_s, "
                        "allow_open_ended, max_events_per_minute, max_frequency_step_hz, allowed_phases, history_file)");
      }
    }
  }
  r.Finish();
  return b;
}

namespace {

[[noreturn]] void Violation(const BenchLimits& lim, const std::string& key, const std::string& what) {
  throw InputError("limit violation (" + lim.file + ": limits." + key + "): " + what + "; nothing sent");
}

std::string F(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The largest number of `times` (sorted) in any window [t, t + 60 s); sets *from to its start.
long MaxPerMinute(const std::vector<double>& times, double* from) {
  long best = 0;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const auto end = std::upper_bound(times.begin(), times.end(), times[i] + 60.0 - 1e-9);
    const long n = end - (times.begin() + static_cast<long>(i));
    if (n > best) {
      best = n;
      *from = times[i];
    }
  }
  return best;
}

}  // namespace

void CheckLimits(const Plan& plan, const BenchLimits& lim, double nominal_hz) {
  std::array<std::optional<double>, 3> since{};  // when each phase left nominal
  std::array<double, 3> freq{nominal_hz, nominal_hz, nominal_hz};
  std::vector<double> times;
  for (std::size_t i = 0; i < plan.grid.size(); ++i) {
    const sim::GridEvent& e = plan.grid[i];
    const std::string ev = "event " + std::to_string(i + 1) + " (" + DescribeEvent(e) + ")";
    if (std::find(lim.allowed_phases.begin(), lim.allowed_phases.end(), e.phases) == lim.allowed_phases.end()) {
      Violation(lim, "allowed_phases", ev + ": phase set \"" + sim::PhasesName(e.phases) + "\" is not allowed");
    }
    if (e.residual_pu && *e.residual_pu < lim.min_residual_pu) {
      Violation(lim, "min_residual_pu", ev + ": residual " + F(*e.residual_pu) + " pu < " + F(lim.min_residual_pu) + " pu");
    }
    if (e.residual_pu && *e.residual_pu > lim.max_residual_pu) {
      Violation(lim, "max_residual_pu", ev + ": residual " + F(*e.residual_pu) + " pu > " + F(lim.max_residual_pu) + " pu");
    }
    for (int x = 0; x < 3; ++x) {
      if (!e.phases[x]) continue;
      if (e.frequency_hz) {
        if (std::abs(*e.frequency_hz - freq[x]) > lim.max_frequency_step_hz + 1e-9) {
          Violation(lim, "max_frequency_step_hz", ev + ": frequency step " + F(*e.frequency_hz - freq[x]) +
                                                      " Hz exceeds " + F(lim.max_frequency_step_hz) + " Hz");
        }
        freq[x] = *e.frequency_hz;
      }
      if (e.clear) {
        if (since[x] && e.t_s + e.ramp_s - *since[x] > lim.max_duration_s + 1e-9) {
          Violation(lim, "max_duration_s", ev + ": phase " + std::string(1, static_cast<char>('a' + x)) + " away from nominal for " +
                                               F(e.t_s + e.ramp_s - *since[x]) + " s > " + F(lim.max_duration_s) + " s");
        }
        since[x].reset();
        freq[x] = nominal_hz;
      } else if (!since[x]) {
        since[x] = e.t_s;
      }
    }
    times.push_back(e.t_s);
  }
  for (int x = 0; x < 3; ++x) {
    if (since[x] && !lim.allow_open_ended) {
      Violation(lim, "allow_open_ended", "phase " + std::string(1, static_cast<char>('a' + x)) +
                                             " is left away from nominal (no clear); give --for, or set "
                                             "allow_open_ended = true");
    }
  }
  std::sort(times.begin(), times.end());
  double from = 0.0;
  const long n = MaxPerMinute(times, &from);
  if (n > lim.max_events_per_minute) {
    Violation(lim, "max_events_per_minute", std::to_string(n) + " events within 60 s from +" + F(from) + " s > " +
                                                std::to_string(lim.max_events_per_minute));
  }
}

namespace {

std::vector<double> ReadHistory(const std::string& file) {
  std::vector<double> v;
  std::ifstream in(file);
  double t;
  while (in >> t) v.push_back(t);
  return v;
}

// Rewrites the history whole (temporary file + rename: never half a history).
bool WriteHistory(const std::string& file, const std::vector<double>& times) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(file).parent_path(), ec);
  const std::string tmp = file + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return false;
    out.precision(17);
    for (double t : times) out << t << "\n";
    out.flush();
    if (!out) return false;
  }
  std::filesystem::rename(tmp, file, ec);
  return !ec;
}

}  // namespace

RateReservation CheckAndRecordRate(const Plan& plan, const BenchLimits& lim, double now_epoch_s) {
  std::vector<double> past;
  for (double t : ReadHistory(lim.history_file))
    if (t > now_epoch_s - 60.0) past.push_back(t);
  std::vector<double> all = past;
  std::vector<double> mine;
  for (const auto& e : plan.grid) mine.push_back(now_epoch_s + plan.start_delay_s + e.t_s);
  all.insert(all.end(), mine.begin(), mine.end());
  std::sort(all.begin(), all.end());
  double from = 0.0;
  const long n = MaxPerMinute(all, &from);
  if (n > lim.max_events_per_minute) {
    Violation(lim, "max_events_per_minute",
              std::to_string(n) + " events within 60 s counting the " + std::to_string(past.size()) +
                  " sent by earlier commands in the last minute (" + lim.history_file + ") > " +
                  std::to_string(lim.max_events_per_minute) + "; wait and retry");
  }
  if (!WriteHistory(lim.history_file, all)) {
    throw InputError("cannot write the event history " + lim.history_file + " (limits.history_file); nothing sent");
  }
  return RateReservation(lim.history_file, mine);
}

void RateReservation::Release() {
  std::vector<double> kept = ReadHistory(file_);
  for (double t : times_) {
    const auto it = std::find(kept.begin(), kept.end(), t);
    if (it != kept.end()) kept.erase(it);
  }
  (void)WriteHistory(file_, kept);
  times_.clear();
}

}  // namespace svoc::fault
