#include "plant_hil/board_emulator/split_emu.hpp"

#include <cmath>
#include <cstdio>

namespace svoc::board {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kSqrt2 = 1.41421356237309504880;
}  // namespace

bool MakeSplitEmuSetup(const app::ParameterTable& t, const std::string& link_text, double wait_ms, SplitEmuSetup* out,
                       std::string* error) {
  const std::string text = link_text.empty() ? t.split.link : link_text;
  SplitEmuSetup s;
  std::string err;
  if (!ParseLinkSpec(text, &s.link, &err)) {
    *error = "--link " + err;
    return false;
  }
  if (!s.link.split) {
    *error = "--link " + text + ": --mode split needs a split link (can:<rate> or canfd:<nominal>/<data>)";
    return false;
  }
  if (!(wait_ms > 0.0 && wait_ms <= 60000.0)) {
    *error = "--wait-ms " + std::to_string(wait_ms) + ": allowed (0, 60000] ms";
    return false;
  }
  const auto& cp = t.controller;
  s.link.bus.max_load = t.split.max_load;
  s.exchange = ChooseSplitExchange(s.link.bus, SplitFrames(s.link.bus.kind), cp.ts_s, t.split.host_allowance_s);
  if (!s.exchange.ok) {
    *error = "--link " + text + ": " + s.exchange.reason;
    return false;
  }
  SplitBoardEmulatorConfig& e = s.emu;
  core::SplitBoardConfig& b = e.board;
  b.divider = static_cast<std::uint32_t>(s.exchange.divider);
  b.variant = s.link.bus.kind == LinkKind::kFd ? core::SplitVariant::kFd : core::SplitVariant::kClassic;
  b.kp_v = static_cast<float>(cp.loop.kp_v);
  b.omega0_rad_s = static_cast<float>(2.0 * kPi * cp.f_n_hz);
  b.split.ts_s = static_cast<float>(cp.ts_s);
  b.split.kp_i = static_cast<float>(cp.loop.kp_i);
  b.split.i_max_pk_a = static_cast<float>(kSqrt2 * cp.loop.i_max_rms_a);
  b.split.max_hold_samples = static_cast<std::uint32_t>(t.split.hold_exchanges * s.exchange.divider);
  b.qsg.k = static_cast<float>(cp.qsg.k);
  b.qsg.k_dc = static_cast<float>(cp.qsg.k_dc);
  b.qsg.ts_s = static_cast<float>(cp.ts_s);
  b.qsg.retune_rad_s = static_cast<float>(2.0 * kPi * cp.qsg.retune_hz);
  e.reference_delay_samples = static_cast<std::uint32_t>(s.exchange.delay_samples);
  e.reference_wait_ns = static_cast<std::int64_t>(wait_ms * 1e6);
  e.deliver_at_n0 = true;  // the simulator's link delay in simulated time
  *out = s;
  return true;
}

std::string DescribeSplitSetup(const SplitEmuSetup& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "link %s: split, exchange %.1f Hz (20 kHz / %d), D = %d samples (%.0f us), bus load %.1f %%",
                s.link.text.c_str(), s.exchange.rate_hz, s.exchange.divider, s.exchange.delay_samples,
                s.exchange.latency_s * 1e6, s.exchange.load * 100.0);
  return buf;
}

}  // namespace svoc::board
