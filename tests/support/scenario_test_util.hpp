// Helpers of the scenario-format tests.
#pragma once

#include <string>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::test {

// The message ParseScenario throws for `text` (named `name`), or "" if it parses.
inline std::string ScenarioError(const std::string& text, const std::string& name = "s.toml") {
  try {
    sim::ParseScenario(text, name);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace svoc::test
