// [plant] table loading: the shipped config loads; bad values give a ConfigError naming the key.
#include <gtest/gtest.h>

#include <string>

#include "model/plant_config.hpp"

namespace svoc::plant {
namespace {

const std::string kGood = R"(
[plant]
solver = "exact"
arkode_step_s = 25e-6
ts_s = 50e-6
lf_h = 2.2e-3
rf_ohm = 0.12
cf_f = 22e-6
lg_h = 1.8e-3
rg_ohm = 0.08
cg_f = 18e-6
vdc_half_v = 110.0
grid_v_rms = 48.0
grid_hz = 60
load_a = { enabled = true, r_ohm = 20.0, l_h = 5e-3 }
load_b = { enabled = false, r_ohm = 30.0, l_h = 6e-3 }
load_c = { enabled = true, r_ohm = 40.0, l_h = 7e-3 }
)";

PlantConfig LoadText(const std::string& text) {
  const toml::table root = svoc::config::ParseString(text, "test.toml");
  svoc::config::TableReader r(root, "test.toml");
  svoc::config::TableReader plant = r.Table("plant");
  return LoadPlantConfig(plant);
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

// Returns the ConfigError message (empty if none was thrown).
std::string ErrorOf(const std::string& text) {
  try {
    LoadText(text);
  } catch (const svoc::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(PlantConfig, GoodTableLoadsEveryValue) {
  const PlantConfig c = LoadText(kGood);
  EXPECT_EQ(c.solver.kind, PlantSolverKind::kExact);
  EXPECT_DOUBLE_EQ(c.solver.arkode_step_s, 25e-6);
  EXPECT_DOUBLE_EQ(c.params.lf_h, 2.2e-3);
  EXPECT_DOUBLE_EQ(c.params.rf_ohm, 0.12);
  EXPECT_DOUBLE_EQ(c.params.cf_f, 22e-6);
  EXPECT_DOUBLE_EQ(c.params.lg_h, 1.8e-3);
  EXPECT_DOUBLE_EQ(c.params.rg_ohm, 0.08);
  EXPECT_DOUBLE_EQ(c.params.cg_f, 18e-6);
  EXPECT_DOUBLE_EQ(c.params.vdc_half_v, 110.0);
  EXPECT_DOUBLE_EQ(c.params.ts_s, 50e-6);
  EXPECT_DOUBLE_EQ(c.params.grid_v_rms, 48.0);
  EXPECT_DOUBLE_EQ(c.params.grid_hz, 60.0);
  EXPECT_TRUE(c.params.load[0].enabled);
  EXPECT_FALSE(c.params.load[1].enabled);
  EXPECT_DOUBLE_EQ(c.params.load[2].r_ohm, 40.0);
  EXPECT_DOUBLE_EQ(c.params.load[2].l_h, 7e-3);
}

TEST(PlantConfig, ShippedConfigLoadsAndEqualsTheDocumentedDefaults) {
  const std::string path = std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml";
  const toml::table root = svoc::config::ParseFile(path);
  svoc::config::TableReader r(root, path);
  svoc::config::TableReader plant = r.Table("plant");
  const PlantConfig c = LoadPlantConfig(plant);
  const PlantParams d;
  EXPECT_EQ(c.solver.kind, PlantSolverKind::kArkode);
  EXPECT_DOUBLE_EQ(c.solver.arkode_step_s, PlantSolverOptions{}.arkode_step_s);
  EXPECT_DOUBLE_EQ(c.params.lf_h, d.lf_h);
  EXPECT_DOUBLE_EQ(c.params.rf_ohm, d.rf_ohm);
  EXPECT_DOUBLE_EQ(c.params.cf_f, d.cf_f);
  EXPECT_DOUBLE_EQ(c.params.lg_h, d.lg_h);
  EXPECT_DOUBLE_EQ(c.params.rg_ohm, d.rg_ohm);
  EXPECT_DOUBLE_EQ(c.params.cg_f, d.cg_f);
  EXPECT_DOUBLE_EQ(c.params.vdc_half_v, d.vdc_half_v);
  EXPECT_DOUBLE_EQ(c.params.ts_s, d.ts_s);
  EXPECT_DOUBLE_EQ(c.params.grid_v_rms, d.grid_v_rms);
  EXPECT_DOUBLE_EQ(c.params.grid_hz, d.grid_hz);
  for (int ph = 0; ph < kPhases; ++ph) {
    EXPECT_EQ(c.params.load[ph].enabled, d.load[ph].enabled);
    EXPECT_DOUBLE_EQ(c.params.load[ph].r_ohm, d.load[ph].r_ohm);
    EXPECT_DOUBLE_EQ(c.params.load[ph].l_h, d.load[ph].l_h);
  }
}

TEST(PlantConfig, NanIsRejectedNamingTheKey) {
  const std::string msg = ErrorOf(Replace(kGood, "lf_h = 2.2e-3", "lf_h = nan"));
  EXPECT_NE(msg.find("plant.lf_h"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;
}

TEST(PlantConfig, OutOfRangeValueIsRejectedNamingKeyAndRange) {
  const std::string msg = ErrorOf(Replace(kGood, "r_ohm = 30.0", "r_ohm = 1.0"));
  EXPECT_NE(msg.find("plant.load_b.r_ohm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
  EXPECT_NE(msg.find("test.toml:"), std::string::npos) << msg;
  const std::string msg2 = ErrorOf(Replace(kGood, "vdc_half_v = 110.0", "vdc_half_v = -5"));
  EXPECT_NE(msg2.find("plant.vdc_half_v"), std::string::npos) << msg2;
}

TEST(PlantConfig, MissingKeyIsRejectedNamingTheKey) {
  const std::string msg = ErrorOf(Replace(kGood, "rg_ohm = 0.08\n", ""));
  EXPECT_NE(msg.find("plant.rg_ohm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
}

TEST(PlantConfig, UnknownKeyAndNonDividingSolverStepAreRejected) {
  const std::string msg = ErrorOf(Replace(kGood, "grid_hz = 60", "grid_hz = 60\ngird_hz = 50"));
  EXPECT_NE(msg.find("plant.gird_hz"), std::string::npos) << msg;
  const std::string msg2 = ErrorOf(Replace(kGood, "arkode_step_s = 25e-6", "arkode_step_s = 15e-6"));
  EXPECT_NE(msg2.find("plant.arkode_step_s"), std::string::npos) << msg2;
  const std::string msg3 = ErrorOf(Replace(kGood, "solver = \"exact\"", "solver = \"cvode\""));
  EXPECT_NE(msg3.find("plant.solver"), std::string::npos) << msg3;
}

}  // namespace
}  // namespace svoc::plant
