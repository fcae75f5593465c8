#include "io_drivers/board/split_budget.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace svoc::board {

std::vector<BusFrame> DefaultSplitFrames(LinkKind kind) {
  const double hb = 100.0;
  switch (kind) {
    case LinkKind::kClassic:
      return {
          {8, false, false, 6.0, 0.0, 0},  // board -> host: 9 phasors, V_dc, STATUS, k (44 B + counters)
          {8, false, false, 4.0, 0.0, 1},  // host -> board: V*, A, s per phase, omega, n0, flags (32 B)
          {8, false, false, 0.0, hb, 0},
          {8, false, false, 0.0, hb, 1},
      };
    case LinkKind::kFd:
      return {
          {48, true, true, 1.0, 0.0, 0},
          {32, true, true, 1.0, 0.0, 1},
          {8, false, false, 0.0, hb, 0},
          {8, false, false, 0.0, hb, 1},
      };
    case LinkKind::kSerial:
    case LinkKind::kVcan:
      return {};
  }
  return {};
}

SplitExchange ChooseSplitExchange(const BusConfig& bus, const std::vector<BusFrame>& frames, double ts_s,
                                  double host_allowance_s) {
  SplitExchange r;
  char buf[400];
  if (bus.kind != LinkKind::kClassic && bus.kind != LinkKind::kFd) {
    r.reason = "the split exchange is chosen for a CAN or CAN FD bus with bit timing (not vcan or serial)";
    return r;
  }
  if (frames.empty()) {
    r.reason = "no frames: nothing to exchange";
    return r;
  }
  const double fs = 1.0 / ts_s;
  const BudgetReport b = ComputeBudget(bus, fs, frames);
  if (b.max_rate_hz <= 0.0) {
    r.reason = "the periodic frames alone exceed the bus's maximum load: " + b.message;
    return r;
  }
  int n = 0;
  for (int k = 1; k <= 1000; ++k) {
    if (fs / k <= b.max_rate_hz * (1.0 + 1e-12)) {
      n = k;
      break;
    }
  }
  if (n == 0) {
    std::snprintf(buf, sizeof buf, "no exchange rate %.0f Hz / N (N <= 1000) fits: the highest is %.2f Hz",
                  fs, b.max_rate_hz);
    r.reason = buf;
    return r;
  }
  double up = 0.0, down = 0.0, longest = 0.0;
  for (const BusFrame& f : frames) {
    const double t = FrameTimeS(bus, f);
    longest = std::max(longest, t);
    (f.direction == 0 ? up : down) += t * f.per_exchange;
  }
  r.ok = true;
  r.divider = n;
  r.rate_hz = fs / n;
  r.load = ComputeBudget(bus, r.rate_hz, frames).load;
  r.latency_s = longest + up + host_allowance_s + longest + down;
  r.delay_samples = static_cast<int>(std::ceil(r.latency_s / ts_s - 1e-9));
  std::snprintf(buf, sizeof buf, "exchange %.1f Hz (%.0f Hz / %d), bus load %.1f %%, latency %.0f us, D = %d samples",
                r.rate_hz, fs, n, r.load * 100.0, r.latency_s * 1e6, r.delay_samples);
  r.reason = buf;
  return r;
}

namespace {

bool ParseRate(const std::string& s, const std::vector<std::pair<const char*, double>>& allowed, double* out) {
  for (const auto& [name, v] : allowed) {
    if (s == name) {
      *out = v;
      return true;
    }
  }
  return false;
}

const std::vector<std::pair<const char*, double>>& NominalRates() {
  static const std::vector<std::pair<const char*, double>> r = {
      {"125k", 125e3}, {"250k", 250e3}, {"500k", 500e3}, {"800k", 800e3}, {"1M", 1e6}};
  return r;
}
const std::vector<std::pair<const char*, double>>& FdNominalRates() {
  static const std::vector<std::pair<const char*, double>> r = {
      {"125k", 125e3}, {"250k", 250e3}, {"500k", 500e3}, {"800k", 800e3}, {"1M", 1e6}, {"2M", 2e6}};
  return r;
}
const std::vector<std::pair<const char*, double>>& DataRates() {
  static const std::vector<std::pair<const char*, double>> r = {
      {"1M", 1e6}, {"2M", 2e6}, {"4M", 4e6}, {"5M", 5e6}, {"8M", 8e6}};
  return r;
}

}  // namespace

bool ParseLinkSpec(const std::string& s, LinkSpec* out, std::string* error) {
  LinkSpec r;
  r.text = s;
  bool ok = false;
  if (s == "per-sample") {
    ok = true;
  } else if (s.rfind("can:", 0) == 0) {
    r.split = true;
    r.bus.kind = LinkKind::kClassic;
    ok = ParseRate(s.substr(4), NominalRates(), &r.bus.nominal_bps);
  } else if (s.rfind("canfd:", 0) == 0) {
    r.split = true;
    r.bus.kind = LinkKind::kFd;
    const std::string rest = s.substr(6);
    const auto slash = rest.find('/');
    ok = slash != std::string::npos && ParseRate(rest.substr(0, slash), FdNominalRates(), &r.bus.nominal_bps) &&
         ParseRate(rest.substr(slash + 1), DataRates(), &r.bus.data_bps) && r.bus.data_bps >= r.bus.nominal_bps;
  }
  if (!ok) {
    if (error) *error = "'" + s + "': allowed forms: " + kLinkForms;
    return false;
  }
  *out = r;
  return true;
}

namespace {

// Round to the LSB and saturate to the symmetric int16 range (-32768 never used).
double Q16(double v, double lsb) noexcept {
  if (!std::isfinite(v)) return 0.0;
  const double raw = std::clamp(std::nearbyint(v / lsb), -32767.0, 32767.0);
  return raw * lsb;
}
double QU16(double v, double lsb) noexcept {
  if (!std::isfinite(v)) return 0.0;
  return std::clamp(std::nearbyint(v / lsb), 0.0, 65535.0) * lsb;
}
// The value congruent to `low` modulo 2^bits closest to `near`.
std::uint64_t Widen(std::uint64_t low, int bits, std::uint64_t near) noexcept {
  const std::uint64_t mod = std::uint64_t{1} << bits, mask = mod - 1;
  const std::int64_t d = static_cast<std::int64_t>((low - near) & mask);
  const std::int64_t half = static_cast<std::int64_t>(mod / 2);
  const std::int64_t delta = d >= half ? d - static_cast<std::int64_t>(mod) : d;
  return delta < 0 && static_cast<std::uint64_t>(-delta) > near ? low & mask
                                                                 : static_cast<std::uint64_t>(static_cast<std::int64_t>(near) + delta);
}

}  // namespace

core::SplitReference QuantizeSplitReference(const SplitReferenceMsg& m, float kp_v, std::uint64_t board_sample) noexcept {
  core::SplitReference r;
  r.valid_from = Widen(m.valid_from & 0xFFFFu, 16, board_sample);
  r.omega_rad_s = static_cast<float>(QU16(m.omega_rad_s, kSplitOmegaLsb));
  r.gate_enable = m.gate_enable;
  for (int x = 0; x < 3; ++x) {
    r.ph[x].v_re = static_cast<float>(Q16(m.v_re[x], kSplitVoltLsb));
    r.ph[x].v_im = static_cast<float>(Q16(m.v_im[x], kSplitVoltLsb));
    r.ph[x].a_re = static_cast<float>(Q16(m.a_re[x], kSplitAmpLsb));
    r.ph[x].a_im = static_cast<float>(Q16(m.a_im[x], kSplitAmpLsb));
    const double s = std::isfinite(m.scale[x]) ? m.scale[x] : 0.0;
    const double raw = std::clamp(std::nearbyint(s * kSplitScaleSteps), 0.0, double(kSplitScaleSteps));
    r.ph[x].kp_v_s = kp_v * static_cast<float>(raw) / static_cast<float>(kSplitScaleSteps);
  }
  return r;
}

SplitFeedbackMsg QuantizeSplitFeedback(const SplitFeedbackMsg& m, std::uint64_t host_sample) noexcept {
  SplitFeedbackMsg q;
  q.sample = Widen(m.sample & 0xFFFFFFFFu, 32, host_sample);
  q.status = m.status;
  q.v_dc_v = QU16(m.v_dc_v, kSplitVdcLsb);
  for (int x = 0; x < 3; ++x) {
    for (int c = 0; c < 2; ++c) {
      q.v_pcc[x][c] = Q16(m.v_pcc[x][c], kSplitVoltLsb);
      q.i_inv[x][c] = Q16(m.i_inv[x][c], kSplitAmpLsb);
      q.v_grid[x][c] = Q16(m.v_grid[x][c], kSplitVoltLsb);
    }
  }
  return q;
}

}  // namespace svoc::board
