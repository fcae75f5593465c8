// SIGINT / SIGTERM / SIGHUP as a request to stop, for the programs that write a run's results
// (svoc-sim, svoc-log-report): the handler only records the signal; the run loop polls it, stops at
// a whole sample, writes what it has as a set marked "interrupted" (metrics.json) and the program
// exits 128 + signal (130 SIGINT, 143 SIGTERM, 129 SIGHUP). NOT real-time safe (Install).
#pragma once

#include <atomic>

namespace svoc::sim {

// The signal received (0: none). Async-signal-safe to set, cheap to poll.
std::atomic<int>& StopSignal();
void InstallStopSignals();
const char* SignalName(int sig);  // "SIGINT", "SIGTERM", "SIGHUP", "signal N"

}  // namespace svoc::sim
