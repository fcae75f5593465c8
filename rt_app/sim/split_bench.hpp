// The split control in simulation (docs/CONTROL_DESIGN.md section 13): every sample the board half
// (the board's portable core, io_drivers/board/core/: BoardCore's trips, BoardQsg, SplitLoop) runs on
// the plant's measurements in float32; every N samples the board's phasors go to the host half
// (control::SplitHost) over the link and its reference comes back valid from n0 = k + D, with the
// wire's quantisation (split_budget.hpp QuantizeSplit*) and optional seeded random frame loss per
// direction. The exchange rate and D come from the bus (ChooseSplitExchange).
// NOT real-time safe (the offline simulator).
#pragma once

#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "io_drivers/board/core/board_core.hpp"
#include "io_drivers/board/core/board_qsg.hpp"
#include "io_drivers/board/core/split_loop.hpp"
#include "io_drivers/board/split_budget.hpp"
#include "plant_hil/model/plant_types.hpp"
#include "rt_app/control/split_host.hpp"

namespace svoc::sim {

struct SplitLinkOptions {
  board::LinkSpec link{};
  std::vector<board::BusFrame> frames;  // empty: protocol v2's, board::SplitFrames(link kind)
  double loss_up = 0.0;                 // probability a board -> host frame set is lost
  double loss_down = 0.0;               // probability a host -> board reference is lost
  std::uint64_t seed = 1;
  // A host -> board outage: every reference of an exchange at t in [outage_down_t0_s, + outage_down_s) is
  // lost (counted with the random losses); t0 < 0: none.
  double outage_down_t0_s = -1.0, outage_down_s = 0.0;
  int hold_exchanges = 3;               // the board's reference goes stale this many exchanges after its n0
  double host_allowance_s = 250e-6;
  // Where the voltage regulator runs: kAuto chooses per link (board::ChooseSplitMode: on the host
  // while the slow path's delay D T_x + N T_x / 2 is within slow_path_budget_s, else on the board;
  // svoc-sim's and svoc-envelope's default), or forced. The default here stays the first mode, which
  // the split HIL (svoc-board-emu --mode split, svoc-rt --link) runs.
  enum class Mode : std::uint8_t { kAuto, kSlowOnHost, kRegulatorOnBoard };
  Mode mode = Mode::kSlowOnHost;
  double slow_path_budget_s = 1.4e-3;
};

struct SplitStats {
  std::string link;               // "can:1M", ...
  int divider = 0, delay_samples = 0;
  std::string mode;               // "slow-on-host" or "regulator-on-board"
  double rate_hz = 0.0, latency_s = 0.0, load = 0.0;
  std::uint64_t exchanges = 0, lost_up = 0, lost_down = 0;
  std::uint64_t stale_samples = 0, board_trips = 0;
  std::uint16_t board_status = 0;  // the last STATUS word
};

class SplitBench {
 public:
  // Throws std::invalid_argument when the link has no exchange that fits (with the reason) or the
  // controller has no host half.
  SplitBench(control::ControllerKind kind, const control::ControllerParams& cp, const SplitLinkOptions& opt);

  // Sample k: the plant's measurements -> what the board applies over [k, k + 1).
  plant::PlantInputs Step(std::uint64_t k, const plant::PlantMeasurements& m);

  control::Controller& controller() noexcept { return host_.controller(); }
  const control::SplitHost& host() const noexcept { return host_; }
  const board::core::SplitLoop& split_loop() const noexcept { return split_; }
  const board::core::BoardCore& board() const noexcept { return core_; }
  SplitStats stats() const;
  double exchange_period_s() const noexcept { return ts_s_ * exchange_.divider; }

 private:
  void Exchange(std::uint64_t k, std::uint16_t status, float v_dc);

  struct InFlight {
    std::uint64_t arrival = 0;
    board::core::SplitReference ref{};
  };
  double ts_s_;
  board::SplitExchange exchange_;
  SplitLinkOptions opt_;
  board::core::SplitMode mode_;
  control::SplitHost host_;
  board::core::BoardCore core_;
  board::core::BoardQsg qsg_;
  board::core::SplitLoop split_;
  float kp_v_;
  board::core::SplitVariant variant_;
  std::deque<InFlight> in_flight_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uni_{0.0, 1.0};
  std::uint64_t lost_up_ = 0, lost_down_ = 0, last_k_ = 0;
  bool was_latched_ = false;
  std::uint64_t board_trips_ = 0;
};

// The exchange for these options, or throws std::invalid_argument with the refusal.
board::SplitExchange SplitExchangeFor(const SplitLinkOptions& opt, double ts_s);

}  // namespace svoc::sim
