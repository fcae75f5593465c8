// Regression tests for the bugs the fuzzers found (docs/FUZZING.md "Findings"); the inputs are also in
// the seed corpora (tests/fuzz/corpus/*/regress_*).
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include <svoc_lcm/grid_event_ack_t.hpp>
#include <svoc_lcm/grid_event_t.hpp>

#include "plant_hil/app/grid_event_msg.hpp"
#include "rt_app/fault/errors.hpp"
#include "rt_app/fault/link.hpp"
#include "rt_app/fault/scpi_profile.hpp"
#include "rt_app/fault/target.hpp"
#include "rt_app/fault/units.hpp"

namespace svoc {
namespace {

svoc_lcm::grid_event_t Sag(std::int64_t at) {
  svoc_lcm::grid_event_t e{};
  e.at_sample = at;
  e.phases[0] = 1;
  e.has_residual = 1;
  e.residual_pu = 0.1;
  return e;
}

// fuzz_lcm_grid_event: two events near sample 2^56 were queued out of time order (the queue's last
// sample is recovered from t_s = sample * Ts, which a double cannot hold exactly there).
TEST(FuzzRegression, GridEventFarFutureSampleIsRejectedNamingTheField) {
  sim::Scenario q;
  plant_app::PlantSummary sum;
  svoc_lcm::grid_event_ack_t ack{};
  const auto chk = plant_app::ApplyGridEvent(Sag(72057594037928036LL), 50e-6, 0, &q, &sum, &ack);
  EXPECT_FALSE(chk.ok());
  EXPECT_EQ(chk.error, 2);
  EXPECT_EQ(chk.field, "at_sample");
  EXPECT_NE(chk.Describe().find("72057594037928036"), std::string::npos) << chk.Describe();
  EXPECT_FALSE(ack.accepted);
  EXPECT_EQ(ack.sample, -1);
  EXPECT_TRUE(q.grid.empty());
  EXPECT_EQ(sum.grid_events_rejected, 1u);
}

TEST(FuzzRegression, GridEventsAtTheLimitStayInTimeOrder) {
  sim::Scenario q;
  plant_app::PlantSummary sum;
  svoc_lcm::grid_event_ack_t a1{}, a2{};
  const std::int64_t lim = plant_app::kMaxGridEventSample;
  EXPECT_TRUE(plant_app::ApplyGridEvent(Sag(lim), 50e-6, 0, &q, &sum, &a1).ok());
  EXPECT_TRUE(plant_app::ApplyGridEvent(Sag(lim - 5), 50e-6, 0, &q, &sum, &a2).ok());
  EXPECT_EQ(a1.sample, lim);
  EXPECT_EQ(a2.sample, lim);  // not before the event already queued
  EXPECT_EQ(sum.grid_events_applied, 2u);
}

class ReplyLink : public fault::Link {
 public:
  explicit ReplyLink(std::string replies) : buf_(std::move(replies)) {}
  void Write(const std::string&) override {}
  std::string ReadLine(double) override {
    std::string line;
    if (!fault::TakeLine(&buf_, &line)) throw fault::TargetError("no reply");
    return line;
  }
  std::string Describe() const override { return "test"; }

 private:
  std::string buf_;
};

// fuzz_scpi: a reply holding a NUL cut the error message short at the NUL (what() is a C string), so
// the operator saw half the answer; control bytes now show as \xNN.
TEST(FuzzRegression, ScpiReplyWithControlBytesIsShownEscaped) {
  EXPECT_EQ(fault::Printable(std::string("Chroma ATE,618\0x\x1b[2J", 20)), "Chroma ATE,618\\x00x\\x1B[2J");
  EXPECT_EQ(fault::Printable("Chroma ATE,61845,1,2"), "Chroma ATE,61845,1,2");
  const fault::ScpiProfile p = fault::LoadProfile(SVOC_SOURCE_DIR "/config/scpi/chroma_61800.toml");
  fault::ScpiTarget t(p, [] { return std::make_unique<ReplyLink>(std::string("Chroma ATE,618\0 61845\n", 22)); },
                      230.0, 50.0, 1.0);
  try {
    (void)t.Identify();
    FAIL() << "identified a garbled reply";
  } catch (const fault::TargetError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("answered \"Chroma ATE,618\\x00 61845\", which does not match the profile"), std::string::npos) << m;
  }
}

// fuzz_units: "--at +20msHz" was reported as "20msHz" (without the sign the user typed).
TEST(FuzzRegression, OffsetErrorQuotesTheTextAsGiven) {
  try {
    (void)fault::ParseOffsetS("--at", "+20msHz", 50.0);
    FAIL();
  } catch (const fault::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("argument --at: \"+20msHz\": unknown unit", 0), 0u) << e.what();
  }
  EXPECT_DOUBLE_EQ(fault::ParseOffsetS("--at", "+20ms", 50.0), 0.02);
}

}  // namespace
}  // namespace svoc
