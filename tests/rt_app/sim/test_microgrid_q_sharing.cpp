// Reactive-power sharing of the islanded microgrid (README "Microgrid"): the criterion (+-5 % of each
// inverter's rating share) as written. The S-VOC does not meet it yet (measured: README); label
// microgrid-acceptance, not run by scripts/test.sh (`ctest -L microgrid-acceptance`).
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace svoc
