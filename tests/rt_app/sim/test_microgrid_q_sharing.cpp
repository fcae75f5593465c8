// Reactive-power sharing of the islanded microgrid (README "Microgrid", docs/CONTROL_DESIGN.md section
// 12): +-5 % of each inverter's rating share, with the line-drop compensation set to the feeders as
// commissioned, and still with a setting 10 % off the real feeders (the compensation's sensitivity:
// a feeder drop mis-set by e leaves about e x the uncompensated error).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <regex>

#include "tests/support/microgrid_test_util.hpp"

namespace svoc {
namespace {

TEST(MicrogridQSharing, TwoEqualInvertersIslandedShareReactivePowerWithin5Pct) {
  const auto& c = test::RunShipped("island_two_equal");
  for (double e : test::BusWindow(c.r, "island").q_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
}

TEST(MicrogridQSharing, InvertersRated2To1IslandedShareReactivePower2To1Within5Pct) {
  const auto& c = test::RunShipped("island_two_ratings_2to1");
  for (double e : test::BusWindow(c.r, "island").q_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
}

// The shipped scenario with every inverter's ldc_r_ohm and ldc_l_h scaled by `factor`.
sim::MicrogridRunResult RunWithLineDropScaled(const std::string& name, double factor) {
  const std::string path = std::string(SVOC_SOURCE_DIR) + "/scenarios/microgrid/" + name + ".toml";
  std::ifstream f(path);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::regex key(R"(\b(ldc_r_ohm|ldc_l_h) = ([0-9.eE+-]+))");
  std::string out;
  auto it = std::sregex_iterator(text.begin(), text.end(), key);
  std::size_t last = 0;
  int n = 0;
  for (; it != std::sregex_iterator(); ++it, ++n) {
    out += text.substr(last, static_cast<std::size_t>(it->position()) - last);
    out += (*it)[1].str() + " = " + std::to_string(std::stod((*it)[2].str()) * factor);
    last = static_cast<std::size_t>(it->position() + it->length());
  }
  out += text.substr(last);
  EXPECT_EQ(n, 4) << "the scenario sets both inverters' ldc_r_ohm and ldc_l_h";
  const sim::Scenario sc = sim::ParseScenario(out, name + "_ldc.toml");
  sim::RunOptions opt;
  opt.solver = plant::PlantSolverKind::kExact;
  return sim::RunMicrogrid(sc, test::ShippedConfig().cp, test::ShippedConfig().pc, opt);
}

TEST(MicrogridQSharing, ALineDropSettingTenPercentOffTheFeedersStillSharesWithin5Pct) {
  for (const char* name : {"island_two_equal", "island_two_ratings_2to1"}) {
    for (double factor : {0.9, 1.1}) {
      SCOPED_TRACE(std::string(name) + " x" + std::to_string(factor));
      const sim::MicrogridRunResult r = RunWithLineDropScaled(name, factor);
      for (double e : test::BusWindow(r, "island").q_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
      for (double e : test::BusWindow(r, "island").p_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
    }
  }
}

// Feeders other than the shipped ones, and no ldc_* keys (each compensation commissioned to its
// feeder as the scenario describes it): two equal inverters behind 0.5 mH / 0.05 ohm and 2.5 mH /
// 0.2 ohm, and a 2:1 pair behind 2 mH / 0.15 ohm (the large one) and 0.7 mH / 0.1 ohm, each with the
// shipped balanced load, share P and Q by rating within +-5 %.
TEST(MicrogridQSharing, OtherFeedersWithoutLineDropKeysShareByRatingWithin5Pct) {
  const char* head = R"(name = "feeders"
duration_s = 2.5
[load]
r_ohm = 11.65
l_h = 10e-3
[initial]
p_total_w = 0.0
[[breaker]]
t_s = 0.5
action = "open"
interrupt = "forced"
[[window]]
name = "island"
t0_s = 1.5
t1_s = 2.5
[microgrid]
bus_c_f = 10e-6
)";
  const char* pairs[] = {
      "[[microgrid.inverter]]\nrating_va = 1000.0\nline_r_ohm = 0.05\nline_l_h = 0.5e-3\n"
      "[[microgrid.inverter]]\nrating_va = 1000.0\nline_r_ohm = 0.2\nline_l_h = 2.5e-3\n",
      "[[microgrid.inverter]]\nrating_va = 1000.0\nline_r_ohm = 0.15\nline_l_h = 2e-3\n"
      "[[microgrid.inverter]]\nrating_va = 500.0\nline_r_ohm = 0.1\nline_l_h = 0.7e-3\n"};
  for (const char* inv : pairs) {
    SCOPED_TRACE(inv);
    const sim::Scenario sc = sim::ParseScenario(std::string(head) + inv, "feeders.toml");
    sim::RunOptions opt;
    opt.solver = plant::PlantSolverKind::kExact;
    const sim::MicrogridRunResult r = sim::RunMicrogrid(sc, test::ShippedConfig().cp, test::ShippedConfig().pc, opt);
    for (double e : test::BusWindow(r, "island").q_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
    for (double e : test::BusWindow(r, "island").p_share_err_pct) EXPECT_LE(std::abs(e), 5.0);
  }
}

}  // namespace
}  // namespace svoc
