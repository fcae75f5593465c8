#include "app/sim_config.hpp"

#include <cstdint>

#include "config/controller_config.hpp"
#include "control/controller.hpp"

namespace svoc::app {

SimConfig LoadSimConfig(const std::string& path) {
  const toml::table root = config::ParseFile(path);
  config::TableReader r(root, path);
  SimConfig c;
  config::TableReader ct = r.Table("controller");
  c.cp = config::LoadControllerParams(ct);
  config::TableReader pt = r.Table("plant");
  c.pc = plant::LoadPlantConfig(pt);
  for (const char* other : {"rt", "hil", "security"}) {  // svoc-rt's and svoc-plant's tables
    if (r.Has(other)) r.Table(other);
  }
  r.Finish();
  return c;
}

std::vector<std::string> ControllerNames() {
  std::vector<std::string> out;
  for (int k = 0; k < 256; ++k) {
    const std::string n = control::ControllerKindName(static_cast<control::ControllerKind>(k));
    if (n == "?") break;
    out.push_back(n);
  }
  return out;
}

}  // namespace svoc::app
