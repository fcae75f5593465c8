// The split control's exchange over a CAN / CAN FD bus (docs/CONTROL_DESIGN.md sections 13.3-13.5):
// the exchange rate (the highest 20 kHz / N that fits the bus at <= max_load), the worst-case
// latency and the delay D in samples, from the frame lengths (bus_budget.hpp FrameTimeS,
// ComputeBudget); the link's specification on a command line ("per-sample", "can:1M",
// "canfd:1M/5M"); and the wire's quantisation of the split's two messages (one function pair, to be
// replaced by protocol v2's encode-decode round trip). Pure; not real-time (returns strings), except
// the Quantize* functions (noexcept, allocation-free).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io_drivers/board/bus_budget.hpp"
#include "io_drivers/board/core/split_frames.hpp"
#include "io_drivers/board/core/split_loop.hpp"

namespace svoc::board {

struct SplitExchange {
  bool ok = false;
  int divider = 0;             // N: 20 kHz / N exchanges per second
  double rate_hz = 0.0;
  double load = 0.0;           // bus load at that rate (0..1)
  double latency_s = 0.0;      // worst case from the board's sample k to its reference's arrival
  int delay_samples = 0;       // D = ceil(latency / T_x): the reference of k is valid from k + D
  std::string reason;          // the refusal, or a one-line summary
};

// frames: BusFrame::direction 0 board -> host, 1 host -> board (bus_budget.hpp SplitFrames).
// host_allowance_s: SocketCAN receive + the host's step + send (section 13.5: 250 us on PREEMPT_RT).
// Latency = one frame in progress + the board's frames + the allowance + one frame in progress +
// the host's frames. Refuses a link without bit timing (vcan), or when no 20 kHz / N <= 1000 fits.
SplitExchange ChooseSplitExchange(const BusConfig& bus, const std::vector<BusFrame>& frames,
                                  double ts_s = 50e-6, double host_allowance_s = 250e-6);

// Where the split's voltage regulator runs for this exchange (docs/CONTROL_DESIGN.md 13.9): on the
// host (SplitMode::kSlowOnHost, the regulator at the exchange rate on the board's phasors) while its
// slow-path delay D T_x + N T_x / 2 is within budget_s (the measured tolerance, [split]
// slow_path_budget_ms), else on the board (kRegulatorOnBoard: the delay reaches only the oscillators).
core::SplitMode ChooseSplitMode(const SplitExchange& ex, double ts_s, double budget_s) noexcept;

// A link specification: "per-sample", "can:<rate>" (classic), "canfd:<nominal>/<data>", rates as
// 125k, 250k, 500k, 800k, 1M (classic and FD nominal; FD nominal also 2M) and 1M, 2M, 4M, 5M, 8M (FD data).
struct LinkSpec {
  bool split = false;          // false: the per-sample mode
  BusConfig bus{};
  std::string text = "per-sample";
};
// False with *error naming the allowed forms.
bool ParseLinkSpec(const std::string& s, LinkSpec* out, std::string* error);
inline constexpr const char* kLinkForms =
    "per-sample, can:<rate> (rate 125k, 250k, 500k, 800k or 1M), canfd:<nominal>/<data> (nominal 125k, 250k, "
    "500k, 800k, 1M or 2M, data 1M, 2M, 4M, 5M or 8M, not below the nominal)";

// Host -> board, as the host computed it (double).
struct SplitReferenceMsg {
  std::uint64_t valid_from = 0;
  double omega_rad_s = 0.0;
  double v_re[3] = {0, 0, 0}, v_im[3] = {0, 0, 0};
  double a_re[3] = {0, 0, 0}, a_im[3] = {0, 0, 0};
  double scale[3] = {0, 0, 0};
  bool gate_enable = false;
};

// Board -> host, as the host decodes it.
struct SplitFeedbackMsg {
  std::uint64_t sample = 0;
  double v_pcc[3][2] = {}, i_inv[3][2] = {}, v_grid[3][2] = {};  // re, im
  double v_dc_v = 0.0;
  std::uint16_t status = 0;
};

// What the board decodes from the reference (protocol v2's encoder and decoder, core/split_frames.hpp:
// float32, round to nearest, saturated, -32768 never sent; s as raw / 255 with the board's own kp_v;
// n0 as 16 bits widened against the board's counter `board_sample`).
core::SplitReference QuantizeSplitReference(const SplitReferenceMsg& m, float kp_v, core::SplitVariant v,
                                            std::uint64_t board_sample) noexcept;
// What the host decodes from the board's measurement (k as 32 bits widened against `host_sample`).
SplitFeedbackMsg QuantizeSplitFeedback(const core::SplitMeasurement& m, core::SplitVariant v,
                                       std::uint64_t host_sample) noexcept;

}  // namespace svoc::board
