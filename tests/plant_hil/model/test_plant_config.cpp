// [plant] table loading: the shipped config loads; bad values give a ConfigError naming the key.
#include <gtest/gtest.h>

#include <string>

#include "plant_hil/model/network_model.hpp"
#include "plant_hil/model/plant_config.hpp"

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
  // The shipped N-branch tables describe the same single inverter.
  const NetworkParams n = NetworkFromPlant(d);
  EXPECT_EQ(c.network.n_branches, 1);
  EXPECT_EQ(c.network.n_loads, 1);
  EXPECT_DOUBLE_EQ(c.network.branch[0].lf_h, n.branch[0].lf_h);
  EXPECT_DOUBLE_EQ(c.network.branch[0].rf_ohm, n.branch[0].rf_ohm);
  EXPECT_DOUBLE_EQ(c.network.branch[0].cf_f, n.branch[0].cf_f);
  EXPECT_DOUBLE_EQ(c.network.branch[0].vdc_half_v, n.branch[0].vdc_half_v);
  EXPECT_DOUBLE_EQ(c.network.branch[0].rating_va, 1000.0);
  EXPECT_FALSE(c.network.branch[0].has_line());
  EXPECT_DOUBLE_EQ(c.network.bus_c_f, 0.0);
  EXPECT_TRUE(c.network.breaker_closed);
  EXPECT_EQ(c.network.breaker_interrupt, Interrupt::kAtCurrentZero);
  EXPECT_DOUBLE_EQ(c.network.grid.cg_f, d.cg_f);  // cg_side = "grid"
}

// Without the N-branch tables (today's files) the N-branch plant is the [plant] inverter.
TEST(PlantConfig, WithoutInverterTablesTheNetworkIsTheSingleInverter) {
  const PlantConfig c = LoadText(kGood);
  EXPECT_EQ(c.network.n_branches, 1);
  EXPECT_DOUBLE_EQ(c.network.branch[0].lf_h, 2.2e-3);
  EXPECT_DOUBLE_EQ(c.network.branch[0].vdc_half_v, 110.0);
  EXPECT_DOUBLE_EQ(c.network.grid.lg_h, 1.8e-3);
  EXPECT_EQ(c.network.n_loads, 1);
  EXPECT_FALSE(c.network.load[0].phase[1].enabled);
  EXPECT_DOUBLE_EQ(c.network.load[0].phase[2].r_ohm, 40.0);
  EXPECT_DOUBLE_EQ(c.network.ts_s, 50e-6);
  EXPECT_DOUBLE_EQ(c.network.grid_hz, 60.0);
}

const std::string kMicrogrid = kGood + R"(
[[plant.inverter]]
rating_va = 2000.0
[[plant.inverter]]
rating_va = 1000.0
lf_h = 3e-3
cf_f = 10e-6
vdc_half_v = 120.0
line_r_ohm = 0.2
line_l_h = 0.5e-3
[plant.bus]
c_f = 4e-6
[plant.breaker]
closed = false
interrupt = "forced"
[[plant.load]]
load_b = { enabled = true, r_ohm = 12.5, l_h = 2e-3 }
)";

TEST(PlantConfig, MicrogridTablesLoadEveryValue) {
  const PlantConfig c = LoadText(kMicrogrid);
  const NetworkParams& n = c.network;
  ASSERT_EQ(n.n_branches, 2);
  EXPECT_DOUBLE_EQ(n.branch[0].rating_va, 2000.0);
  EXPECT_DOUBLE_EQ(n.branch[0].lf_h, 2.2e-3);  // the [plant] default
  EXPECT_DOUBLE_EQ(n.branch[0].rf_ohm, 0.12);
  EXPECT_FALSE(n.branch[0].has_line());
  EXPECT_DOUBLE_EQ(n.branch[1].lf_h, 3e-3);
  EXPECT_DOUBLE_EQ(n.branch[1].rf_ohm, 0.12);
  EXPECT_DOUBLE_EQ(n.branch[1].cf_f, 10e-6);
  EXPECT_DOUBLE_EQ(n.branch[1].vdc_half_v, 120.0);
  EXPECT_DOUBLE_EQ(n.branch[1].line_r_ohm, 0.2);
  EXPECT_DOUBLE_EQ(n.branch[1].line_l_h, 0.5e-3);
  EXPECT_DOUBLE_EQ(n.bus_c_f, 4e-6);
  EXPECT_FALSE(n.breaker_closed);
  EXPECT_EQ(n.breaker_interrupt, Interrupt::kForced);
  ASSERT_EQ(n.n_loads, 2);
  EXPECT_TRUE(n.load[0].phase[0].enabled);  // load_a..load_c of [plant]
  EXPECT_FALSE(n.load[1].phase[0].enabled);
  EXPECT_TRUE(n.load[1].phase[1].enabled);
  EXPECT_DOUBLE_EQ(n.load[1].phase[1].r_ohm, 12.5);
  EXPECT_FALSE(n.load[1].phase[2].enabled);
  EXPECT_EQ(c.params.lf_h, 2.2e-3);  // the single-inverter plant is untouched
  EXPECT_NO_THROW(NetworkModel m(n));
}

TEST(PlantConfig, CgOnTheBusSideMovesTheEmulatorCapacitorIntoTheBus) {
  const PlantConfig c = LoadText(Replace(kMicrogrid, "interrupt = \"forced\"", "interrupt = \"forced\"\ncg_side = \"bus\""));
  EXPECT_DOUBLE_EQ(c.network.grid.cg_f, 0.0);
  EXPECT_DOUBLE_EQ(c.network.bus_c_f, 4e-6 + 18e-6);
  EXPECT_DOUBLE_EQ(c.params.cg_f, 18e-6);  // the single-inverter plant is untouched
  const std::string bad = ErrorOf(Replace(kMicrogrid, "interrupt = \"forced\"", "cg_side = \"left\""));
  EXPECT_NE(bad.find("plant.breaker.cg_side"), std::string::npos) << bad;
}

TEST(PlantConfig, BadMicrogridTablesAreRejectedNamingTheKey) {
  const std::string r_without_l = ErrorOf(Replace(kMicrogrid, "line_l_h = 0.5e-3\n", ""));
  EXPECT_NE(r_without_l.find("plant.inverter[1].line_l_h"), std::string::npos) << r_without_l;
  EXPECT_NE(r_without_l.find("test.toml:"), std::string::npos) << r_without_l;
  // A misspelt optional key is named (with the key meant) before the error its absence causes.
  const std::string typo = ErrorOf(Replace(kMicrogrid, "line_l_h = 0.5e-3", "line_lh = 0.5e-3"));
  EXPECT_NE(typo.find("plant.inverter[1].line_lh"), std::string::npos) << typo;
  EXPECT_NE(typo.find("line_l_h"), std::string::npos) << typo;
  const std::string unknown = ErrorOf(Replace(kMicrogrid, "rating_va = 2000.0", "rating_va = 2000.0\nlf = 1e-3"));
  EXPECT_NE(unknown.find("plant.inverter[0].lf"), std::string::npos) << unknown;
  const std::string no_rating = ErrorOf(Replace(kMicrogrid, "rating_va = 2000.0\n", ""));
  EXPECT_NE(no_rating.find("plant.inverter[0].rating_va"), std::string::npos) << no_rating;
  const std::string range = ErrorOf(Replace(kMicrogrid, "line_r_ohm = 0.2", "line_r_ohm = 20"));
  EXPECT_NE(range.find("plant.inverter[1].line_r_ohm"), std::string::npos) << range;
  EXPECT_NE(range.find("out of range"), std::string::npos) << range;
  const std::string how = ErrorOf(Replace(kMicrogrid, "\"forced\"", "\"now\""));
  EXPECT_NE(how.find("plant.breaker.interrupt"), std::string::npos) << how;
  const std::string no_phase = ErrorOf(Replace(kMicrogrid, "load_b = { enabled = true, r_ohm = 12.5, l_h = 2e-3 }", "r_ohm = 3.0"));
  EXPECT_NE(no_phase.find("plant.load[0]"), std::string::npos) << no_phase;
  std::string five = kMicrogrid;
  for (int i = 0; i < 3; ++i) five += "[[plant.inverter]]\nrating_va = 500.0\n";
  const std::string too_many = ErrorOf(five);
  EXPECT_NE(too_many.find("plant.inverter"), std::string::npos) << too_many;
  EXPECT_NE(too_many.find("at most 4"), std::string::npos) << too_many;
  // Every inverter behind a line and no bus capacitance: the open-breaker bus would have none.
  const std::string lines = Replace(Replace(kMicrogrid, "c_f = 4e-6", "c_f = 0.0"), "rating_va = 2000.0",
                                    "rating_va = 2000.0\nline_l_h = 1e-3");
  const std::string bus = ErrorOf(lines);
  EXPECT_NE(bus.find("plant.bus"), std::string::npos) << bus;
  EXPECT_NE(bus.find("c_f > 0"), std::string::npos) << bus;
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
