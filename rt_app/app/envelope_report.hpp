// svoc-envelope's outputs (format: scenarios/README.md, "svoc-envelope outputs"): results.csv and
// results.json (one row per case x criterion x window x phase: value, limit, verdict), summary.md
// (counts, speed, every failing case with the one svoc-sim command that reproduces it). Each file
// is written whole or not at all (out::WriteWholeFile: a temporary name, checked writes, rename); a
// write that fails throws out::WriteError naming the file.
// NOT real-time safe.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rt_app/sim/matrix.hpp"

namespace svoc::app {

struct CaseOutcome {
  bool received = false;    // the worker returned its metrics document
  bool completed = false;   // the run reached the scenario's end
  bool ok = false;          // completed and every judged verdict passed
  std::string error;        // why not received / not completed
  double wall_s = 0.0;      // worker wall time (fork to reap)
  nlohmann::json metrics;   // the case's metrics.json document (verdicts, trips, events)
};

struct EnvelopeInfo {
  std::string controller, solver, config, out_dir;
  std::string reproduce;        // the svoc-sim command line before "-s FILE" ("/path/svoc-sim")
  std::string reproduce_tail;   // after it ("--solver exact --controller svoc [-c CONFIG]")
  int jobs = 1;
  double elapsed_s = 0.0;       // wall clock of the whole run (first fork to last reap)
  double reference_s = 0.0;     // serial time of single svoc-sim runs of the same cases (0: not given)
  std::string created;          // date
};

struct EnvelopeCounts {
  std::size_t cases = 0, passed = 0, failed = 0, incomplete = 0;
  double case_s = 0.0;          // sum of the workers' wall times
};

EnvelopeCounts Count(const std::vector<sim::MatrixCase>& cases, const std::vector<CaseOutcome>& out);
// In-run parallel efficiency: summed worker time / (jobs x elapsed); against the reference if given.
double Efficiency(const EnvelopeCounts& c, const EnvelopeInfo& info);

void WriteEnvelopeOutputs(const sim::Matrix& m, const std::vector<sim::MatrixCase>& cases,
                          const std::vector<CaseOutcome>& out, const EnvelopeInfo& info);

}  // namespace svoc::app
