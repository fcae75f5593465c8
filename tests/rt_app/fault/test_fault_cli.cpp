// svoc-fault: every argument and every documented error of the command line (no target needed:
// the virtual target, --dry-run, or a real target that is not armed).
#include <gtest/gtest.h>

#include <string>

#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/plan.hpp"
#include "rt_app/fault/units.hpp"
#include "tests/support/fault_test_util.hpp"

namespace svoc::fault {
namespace {

using test::Cli;
using test::CliResult;

bool Has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

// Expects exit 2 with an error that names the argument and mentions `range`.
void ExpectBad(const std::vector<std::string>& args, const std::string& arg, const std::string& range) {
  const CliResult r = Cli(args);
  EXPECT_EQ(r.rc, kExitInput) << r.out << r.err;
  EXPECT_TRUE(Has(r.err, arg)) << "error does not name " << arg << ": " << r.err;
  EXPECT_TRUE(Has(r.err, range)) << "error does not give " << range << ": " << r.err;
}

// ---- units ----
TEST(FaultUnits, AResidualIsReadInPuVoltsOrPercentAndRefusedOutsideItsRange) {
  EXPECT_DOUBLE_EQ(ParseResidualPu("R", "0.1pu", 50.0), 0.1);
  EXPECT_DOUBLE_EQ(ParseResidualPu("R", "5V", 50.0), 0.1);
  EXPECT_DOUBLE_EQ(ParseResidualPu("R", "10%", 50.0), 0.1);
  EXPECT_DOUBLE_EQ(ParseResidualPu("R", "1.2pu", 50.0), 1.2);
  EXPECT_DOUBLE_EQ(ParseResidualPu("R", "0 pu", 50.0), 0.0);
  EXPECT_THROW(ParseResidualPu("R", "1.21pu", 50.0), InputError);
  EXPECT_THROW(ParseResidualPu("R", "61V", 50.0), InputError);
  EXPECT_THROW(ParseResidualPu("R", "-0.1pu", 50.0), InputError);
  EXPECT_THROW(ParseResidualPu("R", "0.1", 50.0), InputError);     // no unit
  EXPECT_THROW(ParseResidualPu("R", "0.1kV", 50.0), InputError);   // unknown unit
  EXPECT_THROW(ParseResidualPu("R", "low", 50.0), InputError);     // not a number
}

TEST(FaultUnits, ADurationIsReadInMsSecondsOrCyclesAndNegativeOrUnknownUnitsAreRefused) {
  EXPECT_DOUBLE_EQ(ParseDurationS("D", "500ms", 50.0), 0.5);
  EXPECT_DOUBLE_EQ(ParseDurationS("D", "0.5s", 50.0), 0.5);
  EXPECT_DOUBLE_EQ(ParseDurationS("D", "25cycles", 50.0), 0.5);
  EXPECT_DOUBLE_EQ(ParseDurationS("D", "1cycle", 50.0), 0.02);
  EXPECT_DOUBLE_EQ(ParseDurationS("D", "0.5cyc", 50.0), 0.01);
  EXPECT_THROW(ParseDurationS("D", "-5ms", 50.0), InputError);
  EXPECT_THROW(ParseDurationS("D", "5min", 50.0), InputError);
  EXPECT_THROW(ParseDurationS("D", "5", 50.0), InputError);
  EXPECT_THROW(ParseDurationS("D", "3601s", 50.0), InputError);
}

TEST(FaultUnits, AnglesFrequenciesOffsetsAndPowersAreReadInTheirUnitsAndRangeChecked) {
  EXPECT_DOUBLE_EQ(ParseAngleDeg("J", "30deg"), 30.0);
  EXPECT_DOUBLE_EQ(ParseAngleDeg("J", "-180deg"), -180.0);
  EXPECT_THROW(ParseAngleDeg("J", "181deg"), InputError);
  EXPECT_THROW(ParseAngleDeg("J", "30"), InputError);
  EXPECT_THROW(ParseAngleDeg("J", "0.5rad"), InputError);
  EXPECT_DOUBLE_EQ(ParseFrequencyHz("F", "49.5Hz"), 49.5);
  EXPECT_THROW(ParseFrequencyHz("F", "60Hz"), InputError);
  EXPECT_THROW(ParseFrequencyHz("F", "49.5"), InputError);
  EXPECT_THROW(ParseFrequencyHz("F", "49.5kHz"), InputError);
  EXPECT_DOUBLE_EQ(ParseOffsetS("A", "now", 50.0), 0.0);
  EXPECT_DOUBLE_EQ(ParseOffsetS("A", "+2s", 50.0), 2.0);
  EXPECT_DOUBLE_EQ(ParseOffsetS("A", "+500ms", 50.0), 0.5);
  EXPECT_DOUBLE_EQ(ParseOffsetS("A", "10cycles", 50.0), 0.2);
  EXPECT_THROW(ParseOffsetS("A", "-2s", 50.0), InputError);
  EXPECT_THROW(ParseOffsetS("A", "soon", 50.0), InputError);
  EXPECT_DOUBLE_EQ(ParsePowerW("P", "600W"), 600.0);
  EXPECT_DOUBLE_EQ(ParsePowerW("P", "0.6kW"), 600.0);
  EXPECT_THROW(ParsePowerW("P", "600"), InputError);
  EXPECT_THROW(ParsePowerW("P", "600var"), InputError);
  EXPECT_DOUBLE_EQ(ParseReactiveVar("Q", "-0.1kvar"), -100.0);
  EXPECT_THROW(ParseReactiveVar("Q", "100W"), InputError);
}

TEST(FaultUnits, AnErrorNamesTheArgumentAndItsAllowedRange) {
  try {
    ParseResidualPu("RESIDUAL", "1.3pu", 50.0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(Has(e.what(), "RESIDUAL"));
    EXPECT_TRUE(Has(e.what(), "[0, 1.2] pu"));
    EXPECT_EQ(e.exit_code(), kExitInput);
  }
  try {
    ParseDurationS("--for", "5min", 50.0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(Has(e.what(), "--for"));
    EXPECT_TRUE(Has(e.what(), "unknown unit \"min\""));
    EXPECT_TRUE(Has(e.what(), "ms, s, cycles"));
  }
}

// ---- event plans ----
TEST(FaultPlan, ASagWithADurationMakesTheEventAndItsClear) {
  SagArgs a;
  a.phases = {true, false, false};
  a.residual_pu = 0.1;
  a.ramp_s = 0.01;
  a.for_s = 0.5;
  a.at_s = 2.0;
  const Plan p = MakeSagPlan(a);
  ASSERT_EQ(p.grid.size(), 2u);
  EXPECT_DOUBLE_EQ(p.start_delay_s, 2.0);
  EXPECT_FALSE(p.grid[0].clear);
  EXPECT_DOUBLE_EQ(*p.grid[0].residual_pu, 0.1);
  EXPECT_DOUBLE_EQ(p.grid[0].ramp_s, 0.01);
  EXPECT_TRUE(p.grid[1].clear);
  EXPECT_DOUBLE_EQ(p.grid[1].t_s, 0.5);
  EXPECT_EQ(p.grid[1].phases, a.phases);
}

TEST(FaultPlan, ASagWithoutADurationLastsUntilClearedAndBadDurationsAreRefused) {
  SagArgs a;
  a.phases = {false, true, true};
  a.residual_pu = 0.05;
  EXPECT_EQ(MakeSagPlan(a).grid.size(), 1u);
  SagArgs none;
  none.phases = {true, false, false};
  EXPECT_THROW(MakeSagPlan(none), InputError);
  a.for_s = 0.0;
  EXPECT_THROW(MakeSagPlan(a), InputError);
  a.for_s = 0.005;
  a.ramp_s = 0.01;
  EXPECT_THROW(MakeSagPlan(a), InputError);
}

// ---- the command line: every argument ----
TEST(FaultCli, ADryRunSagWithEveryArgumentPrintsThePlan) {
  const CliResult r = Cli({"--dry-run", "sag", "a", "0.1pu", "--for", "500ms", "--ramp", "10ms", "--jump", "30deg",
                           "--freq", "49.5Hz", "--at", "+2s"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "start +2.000 s")) << r.out;
  EXPECT_TRUE(Has(r.out, "+0.000 s  a    residual 0.100 pu  jump +30.0 deg  f 49.500 Hz  ramp 0.010 s")) << r.out;
  EXPECT_TRUE(Has(r.out, "+0.500 s  a    clear")) << r.out;
  EXPECT_TRUE(Has(r.out, "dry run: nothing is sent")) << r.out;
}

TEST(FaultCli, FaultIsAnAliasOfSagAndTakesVoltsPercentCyclesAndNow) {
  CliResult r = Cli({"--dry-run", "fault", "bc", "5V", "--for", "25cycles", "--at", "now"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "bc   residual 0.100 pu")) << r.out;
  EXPECT_TRUE(Has(r.out, "+0.500 s  bc   clear")) << r.out;
  EXPECT_TRUE(Has(r.out, "start now")) << r.out;
  r = Cli({"--dry-run", "sag", "abc", "40%"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "abc  residual 0.400 pu")) << r.out;
  EXPECT_TRUE(Has(r.out, "1 grid event(s)")) << r.out;  // until cleared
}

TEST(FaultCli, EveryPhaseSetIsAccepted) {
  for (const char* p : {"a", "b", "c", "ab", "bc", "ca", "abc"}) {
    const CliResult r = Cli({"--dry-run", "sag", p, "0.5pu", "--for", "100ms"});
    EXPECT_EQ(r.rc, kExitOk) << p << ": " << r.err;
  }
}

TEST(FaultCli, ClearDefaultsToAllPhases) {
  CliResult r = Cli({"--dry-run", "clear"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "abc  clear")) << r.out;
  r = Cli({"--dry-run", "clear", "b", "--ramp", "20ms", "--at", "+1s"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "b    clear (nominal amplitude and frequency)  ramp 0.020 s")) << r.out;
}

TEST(FaultCli, RunTakesAPresetNameOrAScenarioFile) {
  CliResult r = Cli({"--dry-run", "run", "fig11_fault_a_0p1"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "+0.500 s  a    residual 0.100 pu")) << r.out;
  EXPECT_TRUE(Has(r.out, "+2.000 s  a    clear")) << r.out;
  r = Cli({"--dry-run", "run", std::string(SVOC_SOURCE_DIR) + "/scenarios/presets/lvrt_2ph_25pct_915ms.toml", "--at", "+1s"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "+1.415 s  bc   clear")) << r.out;
}

TEST(FaultCli, ListNamesEveryPresetAndShowPrintsItsPlan) {
  CliResult r = Cli({"list"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  for (const char* n : {"fig07_existing_voc_fault_a", "fig11_fault_a_0p1", "fig20_fault_bc_0p05_hw",
                        "iec61000_4_34_c3_0pct_0p5cyc", "iec61000_4_34_c3_80pct_250cyc", "lvrt_3ph_25pct_760ms",
                        "lvrt_2ph_75pct_3000ms"}) {
    EXPECT_TRUE(Has(r.out, n)) << n;
  }
  r = Cli({"show", "iec61000_4_34_c3_40pct_10cyc"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "+0.500 s  abc  residual 0.400 pu")) << r.out;
  EXPECT_TRUE(Has(r.out, "+0.700 s  abc  clear")) << r.out;
}

TEST(FaultCli, SetpointTakesATotalOrAPerPhasePower) {
  CliResult r = Cli({"--dry-run", "setpoint", "--p", "600W", "--q", "0.3kvar"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "P* = [200.0, 200.0, 200.0] W  Q* = [100.0, 100.0, 100.0] var")) << r.out;
  r = Cli({"--dry-run", "setpoint", "--p-phase", "100W,200W,300W", "--q-phase", "0var,50var,0var", "--at", "+1s"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "P* = [100.0, 200.0, 300.0] W  Q* = [0.0, 50.0, 0.0] var")) << r.out;
}

// --inverter k: a microgrid HIL's inverter k (its own channels); without it the single-inverter ones.
TEST(FaultCli, InverterKAddressesThatInvertersSetpointAndResetChannels) {
  CliResult r = Cli({"--dry-run", "--inverter", "2", "setpoint", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "SVOC_SETPOINT_2 setpoint_t{p_w = [200, 200, 200]")) << r.out;
  r = Cli({"--dry-run", "--inverter", "4", "reset"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "SVOC_RESET_4 reset_t{seq} and wait for SVOC_RESET_ACK_4")) << r.out;
  r = Cli({"--dry-run", "setpoint", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "SVOC_SETPOINT setpoint_t{")) << r.out;
  r = Cli({"--dry-run", "reset"});
  EXPECT_TRUE(Has(r.out, "SVOC_RESET reset_t{seq} and wait for SVOC_RESET_ACK\n")) << r.out;
}

// setpoint --scenario: the microgrid scenario the bench runs gives inverter k's rating, and P*, Q* are
// checked against it before anything is sent. island_two_ratings_2to1: inverter 1 1000 VA, inverter 2
// 500 VA (S/3 = 166.7 VA per phase): 450 W (150 W per phase) fits inverter 2, 600 W (200 W) does not,
// though both fit the table's 1000 VA; inverter 1 takes 600 W.
TEST(FaultCli, ASetpointWithTheMicrogridScenarioIsCheckedAgainstInverterKsOwnRating) {
  const std::string sc = std::string(SVOC_SOURCE_DIR) + "/scenarios/microgrid/island_two_ratings_2to1.toml";
  CliResult r = Cli({"--dry-run", "--inverter", "2", "setpoint", "--scenario", sc, "--p", "450W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "SVOC_SETPOINT_2 setpoint_t{p_w = [150, 150, 150]")) << r.out;
  EXPECT_TRUE(Has(r.out, "checked against " + sc + ": microgrid.inverter[1].rating_va (inverter 2) = 500 VA")) << r.out;
  ExpectBad({"--dry-run", "--inverter", "2", "setpoint", "--scenario", sc, "--p", "600W"}, "setpoint",
            "microgrid.inverter[1].rating_va (inverter 2)");
  r = Cli({"--dry-run", "--inverter", "1", "setpoint", "--scenario", sc, "--p", "600W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "microgrid.inverter[0].rating_va (inverter 1) = 1000 VA")) << r.out;
  // Without --scenario svoc-fault knows only the table's rating: 600 W passes here (inverter 2's
  // svoc-rt refuses it, tests/system: HilMicrogrid) and the dry run says so.
  r = Cli({"--dry-run", "--inverter", "2", "setpoint", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "controller.s_rated_va; inverter 2's own rating is its scenario's")) << r.out;
}

TEST(FaultCliErrors, ASetpointScenarioThatCannotNameInverterKsRatingIsRefused) {
  const std::string dir = std::string(SVOC_SOURCE_DIR) + "/scenarios/";
  const std::string two = dir + "microgrid/island_two_ratings_2to1.toml";
  ExpectBad({"--dry-run", "--inverter", "3", "setpoint", "--scenario", two, "--p", "100W"}, "--inverter",
            "has 2 inverters: give --inverter 1..2 (got 3)");
  ExpectBad({"--dry-run", "setpoint", "--scenario", two, "--p", "100W"}, "--inverter", "give --inverter 1..2");
  ExpectBad({"--dry-run", "--inverter", "2", "setpoint", "--scenario", dir + "paper/fig09_power_step.toml", "--p",
             "100W"},
            "--scenario", "is not a microgrid scenario");
  ExpectBad({"--dry-run", "--inverter", "2", "setpoint", "--scenario", dir + "no_such_file.toml", "--p", "100W"},
            "--scenario", "no_such_file.toml");
  // One inverter: --inverter may be left out (svoc-rt's default), its rating is checked.
  const CliResult r = Cli({"--dry-run", "setpoint", "--scenario", dir + "microgrid/island_load_step.toml", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "microgrid.inverter[0].rating_va (inverter 1) = 1000 VA")) << r.out;
}

TEST(FaultCli, HelpPerSubcommandDocumentsExitCodes) {
  for (const char* sub : {"sag", "fault", "clear", "run", "list", "show", "status", "setpoint"}) {
    const CliResult r = Cli({sub, "--help"});
    EXPECT_EQ(r.rc, kExitOk) << sub;
    EXPECT_TRUE(Has(r.out, "Exit codes: 0 ok; 1 target or communication error; 2 bad input")) << sub << r.out;
  }
  const CliResult r = Cli({"--help"});
  EXPECT_EQ(r.rc, kExitOk);
  for (const char* o : {"--target", "--host", "--port", "--device", "--baud", "--profile", "--bench", "--arm",
                        "--dry-run", "--timeout"}) {
    EXPECT_TRUE(Has(r.out, o)) << o;
  }
  EXPECT_TRUE(Has(Cli({"sag", "--help"}).out, "--for"));
  EXPECT_TRUE(Has(Cli({"setpoint", "--help"}).out, "--p-phase"));
}

// ---- the command line: every documented error -> exit 2, nothing sent ----
TEST(FaultCliErrors, AnUnknownPhaseSetIsRefusedWithTheAllowedOnes) {
  ExpectBad({"--dry-run", "sag", "d", "0.1pu"}, "PHASES", "allowed: a, b, c, ab, bc, ca, abc");
  ExpectBad({"--dry-run", "sag", "aa", "0.1pu"}, "PHASES", "allowed");
  ExpectBad({"--dry-run", "clear", "x"}, "PHASES", "allowed");
}

TEST(FaultCliErrors, AnInverterOutsideOneToFourOrWithAPlantCommandIsRefused) {
  ExpectBad({"--dry-run", "--inverter", "5", "setpoint", "--p", "600W"}, "--inverter", "allowed 1..4");
  ExpectBad({"--dry-run", "--inverter", "0", "reset"}, "--inverter", "allowed 1..4");
  ExpectBad({"--dry-run", "--inverter", "-1", "reset"}, "--inverter", "allowed 1..4");
  ExpectBad({"--dry-run", "--inverter", "2", "island"}, "--inverter", "`island` is not one inverter's command");
  ExpectBad({"--dry-run", "--inverter", "2", "sag", "a", "0.1pu"}, "--inverter", "`sag` is not one inverter's command");
  ExpectBad({"--inverter", "2", "status"}, "--inverter", "`status` is not one inverter's command");
}

TEST(FaultCliErrors, AResidualOutOfRangeIsRefusedWithTheRangeInItsUnit) {
  ExpectBad({"--dry-run", "sag", "a", "1.3pu"}, "RESIDUAL", "[0, 1.2] pu");
  ExpectBad({"--dry-run", "sag", "a", "-0.1pu"}, "RESIDUAL", "[0, 1.2] pu");
  ExpectBad({"--dry-run", "sag", "a", "70V"}, "RESIDUAL", "[0, 60] V");
  ExpectBad({"--dry-run", "sag", "a", "130%"}, "RESIDUAL", "[0, 120] %");
}

TEST(FaultCliErrors, ANegativeZeroOrShorterThanTheRampDurationIsRefused) {
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--for=-5ms"}, "--for", "negative duration");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--for", "0ms"}, "--for", "> 0");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--ramp=-1ms"}, "--ramp", "negative duration");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--for", "5ms", "--ramp", "10ms"}, "--for", "longer than --ramp");
  ExpectBad({"--dry-run", "clear", "--ramp", "-1ms"}, "--ramp", "negative");
}

TEST(FaultCliErrors, AnUnknownOrMissingUnitIsRefusedWithTheAllowedOnes) {
  ExpectBad({"--dry-run", "sag", "a", "0.1"}, "RESIDUAL", "no unit");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--for", "5min"}, "--for", "allowed: ms, s, cycles");
  ExpectBad({"--dry-run", "sag", "a", "0.1kV"}, "RESIDUAL", "allowed: pu, V, %");
  ExpectBad({"--dry-run", "sag", "a", "--jump", "0.5rad"}, "--jump", "allowed: deg");
  ExpectBad({"--dry-run", "sag", "a", "--freq", "49.5"}, "--freq", "no unit");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--ramp", "fast"}, "--ramp", "not a number");
}

TEST(FaultCliErrors, AJumpFrequencyOrStartOutOfRangeIsRefused) {
  ExpectBad({"--dry-run", "sag", "a", "--jump", "200deg"}, "--jump", "[-180, 180] deg");
  ExpectBad({"--dry-run", "sag", "a", "--freq", "60Hz"}, "--freq", "[45, 55] Hz");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--at=-2s"}, "--at", "negative start offset");
  ExpectBad({"--dry-run", "sag", "a", "0.1pu", "--at", "soon"}, "--at", "not a number");
}

TEST(FaultCliErrors, AnEventThatChangesNothingIsRefused) {
  ExpectBad({"--dry-run", "sag", "a"}, "sag", "changes nothing");
}

TEST(FaultCliErrors, AMalformedScenarioIsRefusedNamingFileLineAndKey) {
  const std::string bad = test::TempFile("bad.toml", "name = \"bad\"\nduration_s = 1.0\n[initial]\np_total_w = 0.0\n"
                                                     "[[grid]]\nt_s = 0.5\nphases = \"d\"\nresidual_pu = 0.1\n");
  CliResult r = Cli({"--dry-run", "run", bad});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "malformed scenario")) << r.err;
  EXPECT_TRUE(Has(r.err, "bad.toml:7")) << r.err;  // file:line
  EXPECT_TRUE(Has(r.err, "phases")) << r.err;
  const std::string syntax = test::TempFile("syntax.toml", "name = \"x\nduration_s = 1.0\n");
  r = Cli({"--dry-run", "run", syntax});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "syntax.toml:1")) << r.err;
  const std::string range = test::TempFile("range.toml", "name = \"r\"\nduration_s = 1.0\n[initial]\np_total_w = 0.0\n"
                                                         "[[grid]]\nt_s = 0.5\nphases = \"a\"\nresidual_pu = 1.5\n");
  r = Cli({"--dry-run", "run", range});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "residual_pu")) << r.err;
  EXPECT_TRUE(Has(r.err, "[0, 1.2]")) << r.err;
  r = Cli({"--dry-run", "run", "/nonexistent/x.toml"});
  EXPECT_EQ(r.rc, kExitInput);
  r = Cli({"--dry-run", "run", "no_such_preset"});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "svoc-fault list")) << r.err;
  r = Cli({"show", "no_such_preset"});
  EXPECT_EQ(r.rc, kExitInput);
}

TEST(FaultCliErrors, BadSetpointsAreRefusedNamingTheOption) {
  ExpectBad({"--dry-run", "setpoint"}, "setpoint", "--p");
  ExpectBad({"--dry-run", "setpoint", "--p", "600"}, "--p", "no unit");
  ExpectBad({"--dry-run", "setpoint", "--p", "600W", "--p-phase", "1W,1W,1W"}, "setpoint", "not both");
  ExpectBad({"--dry-run", "setpoint", "--p-phase", "100W,200W"}, "--p-phase", "three comma-separated");
  ExpectBad({"--dry-run", "setpoint", "--q-phase", "1var,2var,3W"}, "--q-phase", "allowed: var, kvar");
  ExpectBad({"--dry-run", "setpoint", "--p", "2kW"}, "setpoint", "s_rated_va");  // over the rating
  ExpectBad({"--target", "scpi-tcp", "--dry-run", "setpoint", "--p", "600W"}, "setpoint", "virtual target");
}

TEST(FaultCliErrors, ParseErrorsAreExit2) {
  EXPECT_EQ(Cli({}).rc, kExitInput);                                     // no subcommand
  EXPECT_EQ(Cli({"inject"}).rc, kExitInput);                             // unknown subcommand
  EXPECT_EQ(Cli({"--target", "bogus", "clear"}).rc, kExitInput);         // unknown target
  EXPECT_EQ(Cli({"--port", "70000", "clear"}).rc, kExitInput);           // port range
  EXPECT_EQ(Cli({"sag"}).rc, kExitInput);                                // PHASES required
  EXPECT_EQ(Cli({"sag", "a", "0.1pu", "--bogus"}).rc, kExitInput);       // unknown option
  EXPECT_EQ(Cli({"show"}).rc, kExitInput);                               // NAME required
  EXPECT_EQ(Cli({"--bench", "/nonexistent.toml", "--target", "scpi-tcp", "clear"}).rc, kExitInput);
  EXPECT_EQ(Cli({"--target", "scpi-tcp", "--profile", "no_such_vendor", "clear"}).rc, kExitInput);
}

// `--host ""` fell back to config/bench.toml's address and connected. An empty value is exit 2, an
// unset one too, and the shipped bench file names no address at all.
TEST(FaultCliErrors, AnEmptyOrUnsetHostIsExit2AndTheShippedBenchNamesNone) {
  const std::string shipped = std::string(SVOC_SOURCE_DIR) + "/config/bench.toml";
  ExpectBad({"--target", "scpi-tcp", "--host", "", "--arm", "sag", "a", "0.1pu", "--for", "100ms"}, "--host", "empty");
  ExpectBad({"--target", "scpi-serial", "--device", "", "--arm", "clear"}, "--device", "empty");
  const CliResult r = Cli({"--target", "scpi-tcp", "--bench", shipped, "--arm", "sag", "a", "0.1pu", "--for", "100ms"});
  EXPECT_EQ(r.rc, kExitInput) << r.err;
  EXPECT_TRUE(Has(r.err, "no SCPI host: give --host")) << r.err;
  EXPECT_TRUE(Has(r.err, "nothing sent")) << r.err;
  const CliResult d = Cli({"--target", "scpi-tcp", "--bench", shipped, "--dry-run", "sag", "a", "0.1pu", "--for", "100ms"});
  EXPECT_EQ(d.rc, kExitOk) << d.err;
  EXPECT_TRUE(Has(d.out, "(no address set)")) << d.out;
}

// An unknown subcommand was reported as "A subcommand is required".
TEST(FaultCliErrors, AnUnknownSubcommandIsNamed) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"inject", "a"},
                                                std::vector<std::string>{"--timeout", "1s", "--target", "virtual", "sga", "a"}}) {
    const CliResult r = Cli(args);
    EXPECT_EQ(r.rc, kExitInput);
    EXPECT_TRUE(Has(r.err, "unknown subcommand \"" + args[args.size() - 2] + "\"")) << r.err;
    EXPECT_TRUE(Has(r.err, "allowed: sag")) << r.err;
  }
  EXPECT_TRUE(Has(Cli({}).err, "A subcommand is required")) << "no subcommand at all: CLI11's message stays";
}

TEST(FaultCliErrors, RealTargetNotArmedSendsNothing) {
  const CliResult r = Cli({"--target", "scpi-tcp", "--bench", test::BenchFile("b.toml"), "sag", "a", "0.1pu", "--for", "500ms"});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "not armed: nothing sent")) << r.err;
  const CliResult s = Cli({"--target", "scpi-serial", "--device", "/nonexistent", "status"});
  EXPECT_EQ(s.rc, kExitInput) << s.err;
  EXPECT_TRUE(Has(s.err, "not armed")) << s.err;
}

TEST(FaultCliErrors, WhatTheSourcesProfileCannotDoIsRefusedNamingTheOperation) {
  const std::string bench = test::BenchFile("open.toml", 0.0, 5.0, true);
  ExpectBad({"--target", "scpi-tcp", "--bench", bench, "--dry-run", "sag", "a", "--jump", "30deg", "--for", "1s"},
            "phase_jump", "virtual target");
  ExpectBad({"--target", "scpi-tcp", "--bench", bench, "--dry-run", "sag", "a", "--freq", "49.5Hz"}, "frequency",
            "give phases abc");
  ExpectBad({"--target", "scpi-tcp", "--bench", bench, "--dry-run", "clear", "a", "--ramp", "10ms"}, "ramp",
            "cannot ramp an immediate change");
  // An open-ended sag (this bench allows it) is still one transient the source ends by itself, after
  // the bench's max_duration_s (5 s): ramp 10 ms, hold 4.99 s, 1 ms at nominal; so a LIST can ramp it.
  CliResult r = Cli({"--target", "scpi-tcp", "--bench", bench, "--dry-run", "sag", "a", "0.5pu", "--ramp", "10ms"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "> LIST:DWEL 10.0,4990.0,1.0\n")) << r.out;
  r = Cli({"--target", "scpi-tcp", "--bench", bench, "--profile", "ametek_ci", "--dry-run", "sag", "a", "0.5pu", "--ramp",
           "10ms"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "> LIST:VOLT:SLEW 2500.0,MAX,MAX\n")) << r.out;
}

// Outside a HIL (no svoc-plant heartbeat on the bus) the virtual target is a target error, exit 1.
TEST(FaultCli, VirtualTargetWithoutPlantIsATargetError) {
  // A parameter table on LCM groups no HIL uses, so a HIL running on this host cannot answer.
  const std::string cfg = test::TempFile("lonely.toml", test::ShippedTableWith({{"control_url", "\"udpm://239.255.76.99:7997?ttl=0\""},
                                                                          {"ops_url", "\"udpm://239.255.76.99:7998?ttl=0\""}}));
  const std::string key = test::TempFile("lonely.key", "");
  std::filesystem::remove(key);
  ASSERT_EQ(Cli({"--key-file", key, "keygen"}).rc, kExitOk);
  CliResult r = Cli({"--config", cfg, "--key-file", key, "--timeout", "200ms", "sag", "a", "0.1pu", "--for", "500ms"});
  EXPECT_EQ(r.rc, kExitTarget);
  EXPECT_TRUE(Has(r.err, "virtual")) << r.err;
  r = Cli({"--config", cfg, "--timeout", "200ms", "status"});
  EXPECT_EQ(r.rc, kExitTarget);
  ExpectBad({"--timeout", "0ms", "status"}, "--timeout", "> 0");
}

// Command authentication (docs/HIL.md "Security"): keygen writes a 0600 key and never overwrites it;
// without a usable key nothing is sent (exit 2, the message says how to make one); the dry run says
// how the commands would be signed.
TEST(FaultCli, KeygenWritesAnOwnerOnlyKeyAndAMissingKeyRefusesToSend) {
  const std::string key = test::TempFile("keygen.key", "");
  std::filesystem::remove(key);
  CliResult r = Cli({"keygen", key});
  ASSERT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "wrote a new 32-byte key to " + key)) << r.out;
  EXPECT_EQ(std::filesystem::status(key).permissions() & std::filesystem::perms::all, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  r = Cli({"keygen", key});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "not overwritten")) << r.err;
  r = Cli({"--key-file", key, "--dry-run", "setpoint", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "signed: HMAC-SHA256 with the key " + key)) << r.out;
  const std::string missing = key + ".missing";
  r = Cli({"--key-file", missing, "--dry-run", "sag", "a", "0.1pu"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "key NOT usable, a real send would be refused")) << r.out;
  r = Cli({"--key-file", missing, "--timeout", "200ms", "setpoint", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "does not exist")) << r.err;
  EXPECT_TRUE(Has(r.err, "svoc-fault keygen")) << r.err;
  EXPECT_TRUE(Has(r.err, "nothing sent")) << r.err;
  std::filesystem::permissions(key, std::filesystem::perms::group_read, std::filesystem::perm_options::add);
  r = Cli({"--key-file", key, "--timeout", "200ms", "setpoint", "--p", "600W"});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "0640")) << r.err;
}

// svoc-fault reads the parameter table with the loader every program uses: a file svoc-rt or
// svoc-plant refuses ([rt] broken, the plant's ts_s not the controller's) is refused here too,
// exit 2 naming the key, before anything is sent.
TEST(FaultCli, ATableAnotherToolRefusesIsRefusedBeforeAnythingIsSent) {
  const std::vector<std::pair<std::vector<std::pair<std::string, std::string>>, std::string>> cases{
      {{{"period_ns", "100000"}}, "rt.period_ns: 100000 ns differs from controller.ts_s"},
      {{{"log_queue_batches", "1000000"}}, "rt.log_queue_batches: 1000000 is out of range"},
      {{{"ts_s", "100e-6"}}, "differs from controller.ts_s = 0.0001 s"},
      {{{"plant_give_up_s", "-1.0"}}, "hil.plant_give_up_s"},
  };
  int n = 0;
  for (const auto& [keys, message] : cases) {
    const std::string cfg = test::TempFile("refused" + std::to_string(++n) + ".toml", test::ShippedTableWith(keys));
    const CliResult r = Cli({"--config", cfg, "--dry-run", "sag", "a", "0.1pu", "--for", "100ms"});
    EXPECT_EQ(r.rc, kExitInput) << message << ": " << r.out << r.err;
    EXPECT_TRUE(Has(r.err, cfg + ":")) << r.err;
    EXPECT_TRUE(Has(r.err, message)) << r.err;
    EXPECT_FALSE(Has(r.out, "dry run")) << r.out;
  }
  EXPECT_EQ(Cli({"--config", test::TempFile("shipped.toml", test::ShippedTableWith({})), "--dry-run", "sag", "a", "0.1pu",
                 "--for", "100ms"}).rc, kExitOk);
}

// ttl > 0 leaves the host: refused unless [hil] allow_lan = true, and then a warning.
TEST(FaultCli, LanUrlNeedsAllowLanAndWarns) {
  const std::vector<std::pair<std::string, std::string>> lan{{"control_url", "\"udpm://239.255.76.99:7997?ttl=1\""},
                                                             {"ops_url", "\"udpm://239.255.76.99:7998?ttl=0\""}};
  CliResult r = Cli({"--config", test::TempFile("lan.toml", test::ShippedTableWith(lan)), "--dry-run", "sag", "a", "0.1pu"});
  EXPECT_EQ(r.rc, kExitInput);
  EXPECT_TRUE(Has(r.err, "control_url")) << r.err;
  EXPECT_TRUE(Has(r.err, "allow_lan = true")) << r.err;
  auto allowed = lan;
  allowed.emplace_back("allow_lan", "true");
  r = Cli({"--config", test::TempFile("lan_ok.toml", test::ShippedTableWith(allowed)), "--dry-run", "sag", "a", "0.1pu"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.err, "WARNING")) << r.err;
  EXPECT_TRUE(Has(r.err, "ttl=1")) << r.err;
}

TEST(FaultCli, VirtualDryRunPrintsTheMessages) {
  const CliResult r = Cli({"--dry-run", "sag", "bc", "0.1pu", "--for", "1s", "--at", "+500ms"});
  EXPECT_EQ(r.rc, kExitOk) << r.err;
  EXPECT_TRUE(Has(r.out, "SVOC_GRID_EVENT grid_event_t{at_sample = S + 10000, phases = [0, 1, 1], clear = 0, "
                         "has_residual = 1, residual_pu = 0.1,")) << r.out;
  EXPECT_TRUE(Has(r.out, "SVOC_GRID_EVENT grid_event_t{at_sample = S + 30000, phases = [0, 1, 1], clear = 1,")) << r.out;
  const CliResult s = Cli({"--dry-run", "setpoint", "--p", "900W"});
  EXPECT_TRUE(Has(s.out, "SVOC_SETPOINT setpoint_t{p_w = [300, 300, 300], q_var = [0, 0, 0]}")) << s.out;
}

}  // namespace
}  // namespace svoc::fault
