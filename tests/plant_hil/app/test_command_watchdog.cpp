// The gate-driver board's missed-command watchdog (io_drivers/board/command_watchdog.hpp) and
// svoc-plant's wall-clock use of it (plant_hil/app/command_guard.hpp), on a fake clock: the sample
// counter. The assertions of the wall-clock run (test_plant_watchdog.cpp, now a smoke test), exact.
#include <gtest/gtest.h>

#include <cstdint>

#include "io_drivers/board/board_logic.hpp"
#include "io_drivers/board/board_protocol.hpp"
#include "io_drivers/board/command_watchdog.hpp"
#include "plant_hil/app/command_guard.hpp"

namespace svoc::test {
namespace {

TEST(CommandWatchdog, ExpiresOnExactlyTheNMissthSampleWithoutACommand) {
  board::CommandWatchdog wd(3);
  EXPECT_FALSE(wd.armed());
  EXPECT_FALSE(wd.Expired(1000));  // not armed: nothing to miss yet
  wd.OnCommand(499);
  EXPECT_EQ(wd.Misses(499), 0u);
  EXPECT_EQ(wd.Misses(500), 1u);
  EXPECT_FALSE(wd.Expired(501));
  EXPECT_TRUE(wd.Expired(502));
  EXPECT_TRUE(wd.Expired(999));
  wd.OnCommand(1000);
  EXPECT_FALSE(wd.Expired(1000));
  EXPECT_FALSE(wd.Expired(1002));
  EXPECT_TRUE(wd.Expired(1003));
}

TEST(CommandWatchdog, ArmedAtTheFirstSampleItCountsFromThere) {
  board::CommandWatchdog wd(3);
  wd.Arm(7);
  EXPECT_FALSE(wd.Expired(8));
  EXPECT_TRUE(wd.Expired(9));  // samples 7, 8, 9 unanswered
}

TEST(PlantCommandWatchdog, GatesOffAfterThreeMissingCommandsAndBackOnWithAFreshOne) {
  plant_app::PlantCommandWatchdog wd(board::kCmdMissLimit);
  // The wall-clock loop: before step k the newest command is judged; the measurement published after
  // step k (sample k + 1) carries the watchdog's board_status. Commands answer 0..499 and 1000...
  std::int64_t first_off = -1, last_off = -1, first_timeout_meas = -1, last_timeout_meas = -1;
  for (std::uint64_t k = 0; k < 1500; ++k) {
    if (k < 500 || k >= 1000) wd.OnCommand(k);
    const bool fresh = wd.Judge(k);
    if (!fresh && first_off < 0) first_off = static_cast<std::int64_t>(k);
    if (!fresh) last_off = static_cast<std::int64_t>(k);
    if (wd.board_status() & board::status::kTripCmdTimeout) {
      if (first_timeout_meas < 0) first_timeout_meas = static_cast<std::int64_t>(k + 1);
      last_timeout_meas = static_cast<std::int64_t>(k + 1);
    }
  }
  EXPECT_EQ(first_off, 502);  // steps 500, 501 hold the command for 499 (2 misses)
  EXPECT_EQ(last_off, 999);
  EXPECT_EQ(first_timeout_meas, 503);  // the first measurement to say CMD_TIMEOUT
  EXPECT_EQ(last_timeout_meas, 1000);  // measurement 1000 was taken after step 999
  EXPECT_EQ(wd.timeouts(), 1u);
  EXPECT_EQ(wd.timeout_samples(), 498u);  // 502..999
}

TEST(PlantCommandWatchdog, BeforeTheFirstCommandTheGatesAreOffButThatIsNoTimeout) {
  plant_app::PlantCommandWatchdog wd(3);
  for (std::uint64_t k = 0; k < 100; ++k) EXPECT_FALSE(wd.Judge(k));
  EXPECT_EQ(wd.board_status(), 0u);
  EXPECT_EQ(wd.timeouts(), 0u);
  wd.OnCommand(100);
  EXPECT_TRUE(wd.Judge(100));
}

TEST(PlantCommandWatchdog, ALateAnswerCountsFromTheSampleItAnswered) {
  plant_app::PlantCommandWatchdog wd(3);
  wd.OnCommand(10);
  EXPECT_TRUE(wd.Judge(11));
  EXPECT_TRUE(wd.Judge(12));
  wd.OnCommand(11);  // the answer to 11 arrives before step 13: 13 - 11 = 2 misses
  EXPECT_TRUE(wd.Judge(13));
  EXPECT_FALSE(wd.Judge(14));
  EXPECT_EQ(wd.timeouts(), 1u);
}

TEST(PlantCommandWatchdog, TheBoardAndThePlantTurnTheGatesOffOnTheSameSample) {
  board::BoardLogic board;
  plant_app::PlantCommandWatchdog plant(board::kCmdMissLimit);
  std::int64_t board_off = -1, plant_off = -1;
  const std::array<double, 3> i{};
  for (std::uint64_t k = 0; k < 600; ++k) {
    const bool answered = k < 500;
    board.BeginSample(k, i, 200.0);
    board.OnControllerHeartbeat();
    if (answered) {
      board::CommandPayload c;
      c.sample = static_cast<std::uint32_t>(k);
      c.sample_bits = 32;
      c.gate_enable = true;
      board.OnCommand(c);
      plant.OnCommand(k);
    }
    if (!board.EndSample().gates_enabled && board_off < 0) board_off = static_cast<std::int64_t>(k);
    if (!plant.Judge(k) && plant_off < 0) plant_off = static_cast<std::int64_t>(k);
  }
  EXPECT_EQ(board_off, 502);
  EXPECT_EQ(plant_off, board_off);
}

}  // namespace
}  // namespace svoc::test
