// Parameter table loading and setpoint validation: every documented error.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "rt_app/control/controller.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using config::ConfigError;

std::string ShippedText() {
  std::ifstream f(ConfigPath());
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string LoadError(const std::string& text);

// Loads the shipped table with one line replaced (key = value) and returns the error message.
std::string ErrorWith(const std::string& key, const std::string& new_line) {
  std::string text = ShippedText();
  const std::regex re("(^|\\n)" + key + " *=[^\\n]*");
  EXPECT_TRUE(std::regex_search(text, re)) << key;
  text = std::regex_replace(text, re, "$1" + new_line, std::regex_constants::format_first_only);
  return LoadError(text);
}

std::string LoadError(const std::string& text) {
  try {
    const toml::table root = config::ParseString(text, "svoc.toml");
    config::TableReader r(root, "svoc.toml");
    config::TableReader c = r.Table("controller");
    config::LoadControllerParams(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ShippedTableLoads) {
  const auto p = ShippedParams();
  EXPECT_DOUBLE_EQ(p.v_n_rms, 50.0);
  EXPECT_DOUBLE_EQ(p.ts_s, 50e-6);
  EXPECT_DOUBLE_EQ(p.loop.i_max_rms_a, 10.0);
}

TEST(Config, NanValueNamesKeyAndRange) {
  const std::string e = ErrorWith("q_v_droop_pct", "q_v_droop_pct = nan");
  EXPECT_NE(e.find("controller.oscillator.q_v_droop_pct"), std::string::npos) << e;
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;
  EXPECT_NE(e.find("[0.1, 50] %"), std::string::npos) << e;
}

TEST(Config, InfinityIsRejected) {
  const std::string e = ErrorWith("kp_i", "kp_i = +inf");
  EXPECT_NE(e.find("controller.loop.kp_i"), std::string::npos) << e;
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;
  const std::string e2 = ErrorWith("kp_i", "kp_i = -inf");
  EXPECT_NE(e2.find("not finite"), std::string::npos) << e2;
}

TEST(Config, OutOfRangeNamesKeyValueRangeAndLine) {
  const std::string e = ErrorWith("i_max_rms_a", "i_max_rms_a = -3.0");
  EXPECT_NE(e.find("controller.loop.i_max_rms_a"), std::string::npos) << e;
  EXPECT_NE(e.find("-3"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range [0.1, 1000] A rms"), std::string::npos) << e;
  EXPECT_TRUE(std::regex_search(e, std::regex("^svoc\\.toml:[0-9]+:[0-9]+: "))) << e;
}

TEST(Config, MissingKeyIsNamed) {
  const std::string e = ErrorWith("kp_v", "");
  EXPECT_NE(e.find("controller.loop.kp_v: missing"), std::string::npos) << e;
}

TEST(Config, UnknownKeyAndWrongTypeAreRejected) {
  EXPECT_NE(ErrorWith("kp_v", "kp_v = 0.25\nkp_vv = 1").find("controller.loop.kp_vv: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorWith("kp_v", "kp_v = \"fast\"").find("is not a number"), std::string::npos);
}

TEST(Config, AMisspeltKeyIsNamedInsteadOfTheMissingKeyItHides) {
  const std::string e = ErrorWith("kp_v", "kp_vv = 0.25");
  EXPECT_NE(e.find("controller.loop.kp_vv: unknown key (misspelt? did you mean kp_v?)"), std::string::npos) << e;
  EXPECT_EQ(e.find("kp_v: missing"), std::string::npos) << e;
  EXPECT_TRUE(std::regex_search(e, std::regex("^svoc\\.toml:[0-9]+:[0-9]+: "))) << e;
  // A misspelt sub-table too, and a key that differs only in case.
  std::string text = ShippedText();
  text.replace(text.find("[controller.loop]"), 17, "[controller.looop]");
  const std::string t = LoadError(text);
  EXPECT_NE(t.find("controller.looop: unknown key (misspelt? did you mean loop?)"), std::string::npos) << t;
  const std::string c = ErrorWith("ki_v", "KI_V = 80.0");
  EXPECT_NE(c.find("controller.loop.KI_V: unknown key (misspelt? did you mean ki_v?)"), std::string::npos) << c;
  // A missing key with no near miss in the table is reported as missing, as before.
  EXPECT_NE(ErrorWith("kp_v", "").find("controller.loop.kp_v: missing"), std::string::npos);
}

TEST(Config, ValuesArePrintedAsWritten) {
  const toml::table t = config::ParseString("a = 50000.0\nb = 5e-05\nc = 3\nd = \"x\"\ne = -0.0\n", "v.toml");
  EXPECT_EQ(config::DescribeValue(*t.get("a")), "50000.0");
  EXPECT_EQ(config::DescribeValue(*t.get("b")), "5e-05");
  EXPECT_EQ(config::DescribeValue(*t.get("c")), "3");
  EXPECT_EQ(config::DescribeValue(*t.get("d")), "\"x\"");
  EXPECT_EQ(config::DescribeValue(*t.get("e")), "-0.0");
  const std::string e = ErrorWith("max_bad_samples", "max_bad_samples = 3.0");
  EXPECT_NE(e.find("controller.protection.max_bad_samples: 3.0 is not an integer"), std::string::npos) << e;
}

TEST(Config, HysteresisMustBeOrdered) {
  const std::string e = ErrorWith("release_pu", "release_pu = 0.4");
  EXPECT_NE(e.find("controller.fault.release_pu"), std::string::npos) << e;
  EXPECT_NE(e.find("greater than detect_pu"), std::string::npos) << e;
}

TEST(Config, SyntaxErrorGivesFileAndLine) {
  try {
    config::ParseString("[controller]\nv_n_rms = = 3\n", "bad.toml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("bad.toml:2:", 0), 0u) << e.what();
  }
}

TEST(Config, MissingFileIsReported) {
  EXPECT_THROW(config::LoadControllerParamsFromFile("/nonexistent/svoc.toml"), ConfigError);
}

class SetpointTest : public ::testing::Test {
 protected:
  std::unique_ptr<control::Controller> c =
      control::MakeController(control::ControllerKind::kSvoc, ShippedParams());
};

TEST_F(SetpointTest, ValidSetpointIsAcceptedAndBecomesTheTarget) {
  const auto r = c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0));
  EXPECT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(c->telemetry().setpoint_target.p_w[1], 200.0);
}

TEST_F(SetpointTest, NanInfAndOverRatingAreRejectedReportedAndChangeNothing) {
  ASSERT_TRUE(c->SetSetpoint(PowerSetpoint::Total(600.0, 0.0)).ok());
  const auto before = c->telemetry().setpoint_target;
  struct Case {
    PowerSetpoint sp;
    control::SetpointError err;
    std::string text;
  };
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  std::vector<Case> cases{
      {{{200, nan, 200}, {0, 0, 0}}, control::SetpointError::kNotFinite, "P*_b = nan W is not finite"},
      {{{200, 200, 200}, {0, 0, inf}}, control::SetpointError::kNotFinite, "Q*_c = inf var is not finite"},
      {{{-inf, 200, 200}, {0, 0, 0}}, control::SetpointError::kNotFinite, "P*_a = -inf W"},
      {{{300, 300, 300}, {200, 0, 0}}, control::SetpointError::kOverRating, "phase a apparent power"},
      {PowerSetpoint::Total(1200.0, 0.0), control::SetpointError::kOverRating, "333.333 VA"},
  };
  std::uint64_t n = c->telemetry().rejected_setpoints;
  for (const auto& k : cases) {
    const auto r = c->SetSetpoint(k.sp);
    EXPECT_EQ(r.error, k.err);
    const std::string msg = control::Describe(r);
    EXPECT_NE(msg.find(k.text), std::string::npos) << msg;
    EXPECT_EQ(c->telemetry().rejected_setpoints, ++n);
    for (int x = 0; x < 3; ++x) {
      EXPECT_EQ(c->telemetry().setpoint_target.p_w[x], before.p_w[x]);
      EXPECT_EQ(c->telemetry().setpoint_target.q_var[x], before.q_var[x]);
    }
  }
  // Exactly at the rating is allowed (the range is closed).
  EXPECT_TRUE(c->SetSetpoint(PowerSetpoint::Total(1000.0, 0.0)).ok());
}

TEST(ControllerKind, NamesRoundTripAndUnknownIsRefused) {
  for (auto k : {control::ControllerKind::kSvoc, control::ControllerKind::kSvocNoEstimator,
                 control::ControllerKind::kBaseline}) {
    control::ControllerKind back{};
    ASSERT_TRUE(control::ParseControllerKind(control::ControllerKindName(k), &back));
    EXPECT_EQ(back, k);
  }
  control::ControllerKind dummy{};
  EXPECT_FALSE(control::ParseControllerKind("dvoc", &dummy));
}

}  // namespace
}  // namespace svoc::test
