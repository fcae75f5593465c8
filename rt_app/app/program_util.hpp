// What the offline programs (svoc-sim, svoc-envelope) share besides the parameter table: the
// controller names they accept, from the one table (control::ControllerKindName), and the way they
// run their plotting scripts. NOT real-time safe.
#pragma once

#include <string>
#include <vector>

namespace svoc::app {

// "svoc", "svoc-noest", "baseline": every control::ControllerKind by its name (common/names.hpp).
std::vector<std::string> ControllerNames();
// "arkode", "exact": every plant::PlantSolverKind by its name (common/names.hpp).
std::vector<std::string> SolverNames();
// The names table as `svoc-sim --list-names` prints it for the scripts (scripts/report.py, the console):
// one line per list, "controllers svoc svoc-noest baseline", "solvers arkode exact", then one line per
// trip cause, "trip_cause 2 dc-link undervoltage" (its code, then its name to the end of the line).
std::string NamesListing();

// Runs argv[0] (an absolute path) with the arguments and waits: true if it exited with status 0
// (the plotting scripts, with Debian's /usr/bin/python3).
bool RunProgram(const std::vector<std::string>& argv);

}  // namespace svoc::app
