// The parameter table as every program loads it (rt_app/param_table/param_table.hpp): all tables present are
// validated, cross-table checks at load, [rt] ranges that fit the machine.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "rt_app/param_table/param_table.hpp"

namespace svoc::test {
namespace {

std::string Shipped() {
  std::ifstream f(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The shipped table with the first line matching `re` replaced; the load error ("" if it loads).
std::string ErrorWith(const std::string& re, const std::string& line, app::TableNeeds needs = {}) {
  std::string text = Shipped();
  const std::regex r(re);
  EXPECT_TRUE(std::regex_search(text, r)) << re;
  text = std::regex_replace(text, r, line, std::regex_constants::format_first_only);
  try {
    app::ParseParameterTable(text, "svoc.toml", needs);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

// The 1-based number of the shipped table's first line matching `re` (0 if none).
int ShippedLineOf(const std::string& re) {
  std::ifstream f(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  const std::regex r(re);
  int line = 0;
  for (std::string l; std::getline(f, l);) {
    ++line;
    if (std::regex_search(l, r)) return line;
  }
  return 0;
}

TEST(ParameterTable, TheShippedTableLoadsWithEveryTable) {
  const app::ParameterTable t =
      app::LoadParameterTable(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml", {.rt = true, .hil = true, .security = true});
  EXPECT_TRUE(t.has_rt && t.has_hil && t.has_security);
  EXPECT_DOUBLE_EQ(t.controller.ts_s, t.plant.params.ts_s);
  EXPECT_EQ(t.rt.log_queue_batches, 4096);
}

TEST(ParameterTable, APlantSampleTimeOtherThanTheControllersIsRefusedNamingBothPlaces) {
  const std::string e = ErrorWith("\\nts_s = 50e-6( +# \\[s\\] macro step)", "\nts_s = 100e-6$1");
  // The line of the plant's ts_s in the shipped table (the first "ts_s = " line is the controller's).
  const int plant_line = ShippedLineOf("^ts_s = 50e-6 +# \\[s\\] macro step");
  ASSERT_GT(plant_line, 10);
  EXPECT_TRUE(std::regex_search(e, std::regex("^svoc\\.toml:" + std::to_string(plant_line) +
                                              ":[0-9]+: plant\\.ts_s: 0\\.0001 s differs from "
                                              "controller\\.ts_s = 5e-05 s \\(svoc\\.toml:10:[0-9]+\\)")))
      << e;
}

TEST(ParameterTable, AWallClockPeriodOtherThanTheControllersSampleTimeIsRefusedNamingBothPlaces) {
  const std::string e = ErrorWith("\\nperiod_ns = 50000 ", "\nperiod_ns = 100000 ");
  const int period_line = ShippedLineOf("^period_ns = 50000 ");  // the line of [rt] period_ns
  ASSERT_GT(period_line, 10);
  EXPECT_TRUE(std::regex_search(e, std::regex("^svoc\\.toml:" + std::to_string(period_line) +
                                              ":[0-9]+: rt\\.period_ns: 100000 ns differs from "
                                              "controller\\.ts_s = 5e-05 s \\(svoc\\.toml:10:[0-9]+\\): .* must be 50000 ns")))
      << e;
  EXPECT_EQ(app::ExpectedPeriodNs(50e-6), 50000);
  EXPECT_EQ(app::ExpectedPeriodNs(1.0 / 20000.0), 50000);  // rounded, not truncated
}

TEST(ParameterTable, RtHilAndSecurityAreValidatedByEveryToolThatReadsTheFile) {
  // A tool that does not use [rt] (svoc-sim, svoc-log-report) still refuses a broken one.
  EXPECT_NE(ErrorWith("\\nperiod_ns = 50000 ", "\nperiod_nss = 50000 ").find("rt.period_nss: unknown key (misspelt? "
                                                                            "did you mean period_ns?)"),
            std::string::npos);
  EXPECT_NE(ErrorWith("\\nplant_give_up_s = [^ ]+", "\nplant_give_up_s = -1.0").find("hil.plant_give_up_s"),
            std::string::npos);
  EXPECT_NE(ErrorWith("\\nreplay_window_s = [^ ]+", "\nreplay_window_s = 0.0").find("security.replay_window_s"),
            std::string::npos);
  // ... and a tool that needs a table refuses its absence.
  EXPECT_NE(ErrorWith("\\[rt\\]", "[rtx]", {.rt = true}).find("rtx: unknown key (misspelt? did you mean rt?)"),
            std::string::npos);
}

TEST(ParameterTable, TheSplitTableNamesTheFieldAndTheAllowedFormsOfABadValue) {
  const app::ParameterTable t = app::ParseParameterTable(Shipped(), "svoc.toml");
  EXPECT_TRUE(t.has_split);
  EXPECT_EQ(t.split.link, "per-sample");
  EXPECT_EQ(t.split.hold_exchanges, 3);
  EXPECT_DOUBLE_EQ(t.split.host_allowance_s, 250e-6);
  EXPECT_DOUBLE_EQ(t.split.max_load, 0.8);
  EXPECT_EQ(ErrorWith("\\[split\\]\nlink = \"per-sample\"", "[split]\nlink = \"canfd:1M/5M\""), "");
  const std::string bad = ErrorWith("\\[split\\]\nlink = \"per-sample\"", "[split]\nlink = \"can:2M\"");
  EXPECT_NE(bad.find("split.link"), std::string::npos) << bad;
  EXPECT_NE(bad.find("allowed forms"), std::string::npos) << bad;
  const std::string hold = ErrorWith("hold_exchanges = 3", "hold_exchanges = 0");
  EXPECT_NE(hold.find("split.hold_exchanges"), std::string::npos) << hold;
  EXPECT_NE(hold.find("1"), std::string::npos) << hold;
}

TEST(ParameterTable, AFloatGivenForAnIntegerIsPrintedAsWritten) {
  const std::string e = ErrorWith("\\nperiod_ns = 50000 ", "\nperiod_ns = 50000.0 ");
  EXPECT_NE(e.find("rt.period_ns: 50000.0 is not an integer"), std::string::npos) << e;
}

TEST(RtConfig, TheLogRingHasABoundThatFitsAMachine) {
  const std::string e = ErrorWith("\\nlog_queue_batches = 4096", "\nlog_queue_batches = 1000000");
  EXPECT_NE(e.find("rt.log_queue_batches: 1000000 is out of range (expected an integer in [16, 65536])"),
            std::string::npos) << e;
  EXPECT_EQ(ErrorWith("\\nlog_queue_batches = 4096", "\nlog_queue_batches = 65536"), "");
}

TEST(RtConfig, TheHeapAndTheLogRingMustFitHalfOfTheAvailableMemory) {
  app::RtConfig rt;
  rt.prefault_heap_kb = 65536;  // 64 MiB
  rt.log_queue_batches = 4096;
  const std::uint64_t ring = 4096ull * 16000, gib = 1ull << 30;  // ~62.5 MiB
  EXPECT_EQ(app::CheckMemoryFits(rt, ring, 4 * gib), "");
  EXPECT_EQ(app::CheckMemoryFits(rt, 0, 200ull << 20), "");  // no --log: 64 MiB of 100 MiB
  const std::string m = app::CheckMemoryFits(rt, ring, 200ull << 20);
  EXPECT_NE(m.find("[rt] prefault_heap_kb (64 MiB) + the --log ring of log_queue_batches = 4096 events (62 MiB) = 126 MiB"),
            std::string::npos) << m;
  EXPECT_NE(m.find("(200 MiB available)"), std::string::npos) << m;
  EXPECT_EQ(app::CheckMemoryFits(rt, ring, 0), "") << "unknown memory: not refused";
}

}  // namespace
}  // namespace svoc::test
