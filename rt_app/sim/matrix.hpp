// Test matrices for svoc-envelope (format: scenarios/README.md, "Test matrices"): families of cases
// (faults over phase sets x residual x phase jump x duration, frequency steps and ramps, setpoint
// steps, setpoint steps during a fault, successive faults), each case a complete scenario file with
// the matrix's [acceptance] criteria that apply to its family. LoadMatrix checks the whole matrix
// before anything runs: every key, every range, and every criterion against every case it applies
// to (errors name the matrix file, line, key, value and allowed range; config::ConfigError).
// NOT real-time safe (start-up only).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {

struct MatrixCase {
  std::string name, family, kind;
  // The case's parameters, for the tables and heat maps (absent keys: not a parameter of the kind):
  // phases, residual_pu, phase_jump_deg, fault_s, frequency_hz, rocof_hz_s, load, step.
  std::map<std::string, std::string> params;
  std::string file;   // where the case file is written (cases_dir/NAME.toml)
  std::string text;   // the case file: a complete scenario, reproducible with svoc-sim
  Scenario scenario;  // parsed from text
};

struct Matrix {
  std::string name, description, file;
  std::vector<std::string> families;
  std::vector<MatrixCase> cases;
};

struct MatrixOptions {
  std::string cases_dir = "cases";  // directory the case files will be written to (names their `file`)
  double f_n_hz = 50.0;             // the grid's nominal frequency (ramp durations): [plant] grid_hz
};

Matrix LoadMatrix(const std::string& path, const MatrixOptions& opt);
Matrix ParseMatrix(const std::string& text, const std::string& name, const MatrixOptions& opt);

}  // namespace svoc::sim
