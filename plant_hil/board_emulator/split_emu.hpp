// svoc-board-emu --mode split: the board's split mode (SplitBoardEmulator) configured from the
// parameter table and a link specification, and its run over SocketCAN.
// The exchange (divider N, delay D) is board::ChooseSplitExchange's for the link's bus with the
// [split] table's max_load and host_allowance_us, the same choice svoc-sim's link model and svoc-rt
// make; the board's gains, current clamp and QSG tuning are the controller table's (as in
// rt_app/sim/split_bench.cpp), so the emulator's board half is configured like the simulator's.
// Not real-time safe (set-up); the run's per-sample path is SplitBoardEmulator::RunSample's.
#pragma once

#include <cstdint>
#include <string>

#include "io_drivers/board/split_budget.hpp"
#include "plant_hil/board_emulator/split_board_emulator.hpp"
#include "rt_app/param_table/param_table.hpp"

namespace svoc::board {

struct SplitEmuSetup {
  LinkSpec link{};
  SplitExchange exchange{};
  SplitBoardEmulatorConfig emu{};
};

// The split set-up for `link_text` (empty: the table's [split] link). False with *error naming the
// field and the allowed forms / the refusal (a per-sample link, no exchange that fits the bus).
bool MakeSplitEmuSetup(const app::ParameterTable& t, const std::string& link_text, double wait_ms, SplitEmuSetup* out,
                       std::string* error);

// One line: the link, exchange rate, N, D, load.
std::string DescribeSplitSetup(const SplitEmuSetup& s);

}  // namespace svoc::board
