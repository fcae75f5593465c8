// config/bench.toml: the real bench's AC source (target) and the safety limits every command is
// checked against before anything is sent to real hardware.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "rt_app/fault/plan.hpp"

namespace svoc::fault {

struct BenchTarget {
  std::string kind = "scpi-tcp";     // "scpi-tcp" | "scpi-serial"
  std::string host;                  // none by default: the operator names the bench's source
  int port = 5025;
  std::string device = "/dev/ttyUSB0";
  int baud = 9600;
  std::string profile = "chroma_61800";  // config/scpi/<profile>.toml
  double nominal_v_rms = 50.0;
  double nominal_hz = 50.0;
  double timeout_s = 2.0;            // per reply
};

struct BenchLimits {
  double min_residual_pu = 0.0;
  double max_residual_pu = 1.1;
  double max_duration_s = 5.0;       // from leaving nominal to the clear
  bool allow_open_ended = false;     // events without a clear in the same command
  std::vector<std::array<bool, 3>> allowed_phases;
  int max_events_per_minute = 20;    // in any 60 s window of the command
  double max_frequency_step_hz = 1.0;
  std::string history_file;          // events sent by earlier commands (for max_events_per_minute)
  std::string file;                  // for messages
};

struct Bench {
  BenchTarget target;
  BenchLimits limits;
};

// Throws config::ConfigError (file:line: key: problem) for a malformed file.
Bench LoadBench(const std::string& path);

// Every check of the limits against the plan; throws InputError ("limit violation ...") on the first.
void CheckLimits(const Plan& plan, const BenchLimits& lim, double nominal_hz);

// The plan's events recorded in the history by CheckAndRecordRate. Release() takes them out again when
// nothing reached the source (refused connection, wrong instrument, a failure before the first event
// step): the history counts only commands that were sent.
class RateReservation {
 public:
  RateReservation(std::string history_file, std::vector<double> times)
      : file_(std::move(history_file)), times_(std::move(times)) {}
  void Release();

 private:
  std::string file_;
  std::vector<double> times_;
};

// max_events_per_minute across commands: the plan's events (at now + start delay + t) together with
// the events of earlier commands in lim.history_file must not exceed the limit in any 60 s window.
// Throws InputError; on success appends the plan's event times to the history before sending (an event
// that fails to go out after the first one was sent still counts, which errs on the safe side).
RateReservation CheckAndRecordRate(const Plan& plan, const BenchLimits& lim, double now_epoch_s);

}  // namespace svoc::fault
