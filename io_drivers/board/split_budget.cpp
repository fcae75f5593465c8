#include "io_drivers/board/split_budget.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace svoc::board {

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

core::SplitMode ChooseSplitMode(const SplitExchange& ex, double ts_s, double budget_s) noexcept {
  const double slow_path_s = ex.delay_samples * ts_s + 0.5 * ex.divider * ts_s;
  return slow_path_s <= budget_s ? core::SplitMode::kSlowOnHost : core::SplitMode::kRegulatorOnBoard;
}

core::SplitReference QuantizeSplitReference(const SplitReferenceMsg& m, float kp_v, core::SplitVariant v,
                                            std::uint64_t board_sample) noexcept {
  core::SplitReference r;
  r.valid_from = m.valid_from;
  r.omega_rad_s = static_cast<float>(m.omega_rad_s);
  r.gate_enable = m.gate_enable;
  for (int x = 0; x < 3; ++x) {
    r.ph[x].v_re = static_cast<float>(m.v_re[x]);
    r.ph[x].v_im = static_cast<float>(m.v_im[x]);
    r.ph[x].a_re = static_cast<float>(m.a_re[x]);
    r.ph[x].a_im = static_cast<float>(m.a_im[x]);
    r.ph[x].kp_v_s = kp_v * static_cast<float>(m.scale[x]);
  }
  core::SplitEncoder enc;
  core::SplitDecoder dec(kp_v);
  core::SplitFrame f[core::kSplitRefFrames];
  const int n = enc.EncodeReference(r, kp_v, v, f);
  for (int j = 0; j < n; ++j) {
    if (dec.OnFrame(f[j], board_sample) == core::SplitRx::kReference) return dec.reference();
  }
  return core::SplitReference{};  // not reached: the codec decodes what it encoded
}

SplitFeedbackMsg QuantizeSplitFeedback(const core::SplitMeasurement& m, core::SplitVariant v,
                                       std::uint64_t host_sample) noexcept {
  core::SplitEncoder enc;
  core::SplitDecoder dec;
  core::SplitFrame f[core::kSplitMeasFrames];
  const int n = enc.EncodeMeasurement(m, v, f);
  SplitFeedbackMsg q;
  for (int j = 0; j < n; ++j) {
    if (dec.OnFrame(f[j], 0) != core::SplitRx::kMeasurement) continue;
    const core::SplitMeasurement& d = dec.measurement();
    q.sample = core::WidenSample32(host_sample, d.k);
    q.status = d.status;
    q.v_dc_v = d.v_dc_v;
    for (int x = 0; x < 3; ++x) {
      q.v_pcc[x][0] = d.v_pcc[x].re;
      q.v_pcc[x][1] = d.v_pcc[x].im;
      q.i_inv[x][0] = d.i_inv[x].re;
      q.i_inv[x][1] = d.i_inv[x].im;
      q.v_grid[x][0] = d.v_grid[x].re;
      q.v_grid[x][1] = d.v_grid[x].im;
    }
  }
  return q;
}

}  // namespace svoc::board
