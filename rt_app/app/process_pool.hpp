// Runs independent jobs in forked worker processes, at most `jobs` at a time (svoc-envelope's cases).
// Each job is one fork: the child runs work(i) and writes the returned text to a pipe, the parent
// collects it. Processes rather than threads: a job that crashes (a solver abort, a signal) or hangs
// (killed at timeout_s) loses only itself, every job starts from the parent's clean state (no shared
// allocator, caches or statics between cases), and its memory is returned when it exits; a fork costs
// ~1 ms against the 20-200 ms of a case.
// The parent must be single-threaded when RunInChildren is called (fork). NOT real-time safe.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace svoc::app {

struct PoolOptions {
  int jobs = 1;
  double timeout_s = 300.0;  // per job, wall clock; then SIGKILL
};

struct PoolResult {
  bool completed = false;  // the child exited with status 0
  std::string output;      // what work(i) returned
  std::string error;       // why not completed ("killed by signal 9 (timed out after 300 s)", "exit status 3")
  double wall_s = 0.0;     // fork to reap
};

// work(i) runs in the child (its exceptions end the child with status 3 and their what() on stderr);
// on_done(i, result) runs in the parent as each job ends, in completion order.
void RunInChildren(std::size_t n, const PoolOptions& opt, const std::function<std::string(std::size_t)>& work,
                   const std::function<void(std::size_t, PoolResult&&)>& on_done);

// CPUs this process may run on (sched_getaffinity), at least 1.
int AvailableCpus();

}  // namespace svoc::app
