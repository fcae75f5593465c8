#include "rt_app/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace svoc::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Events in time order (setpoints and grid events), each ending at the next one or the end.
struct TimedEvent {
  double t;
  std::string kind, label;
  const GridEvent* grid;  // null for setpoints
};

std::vector<TimedEvent> EventsInOrder(const Scenario& sc) {
  std::vector<TimedEvent> evs;
  for (const auto& s : sc.setpoints) evs.push_back({s.t_s, "setpoint", "setpoint change", nullptr});
  for (const auto& g : sc.grid) evs.push_back({g.t_s, "grid", g.label, &g});
  std::stable_sort(evs.begin(), evs.end(), [](const TimedEvent& a, const TimedEvent& b) { return a.t < b.t; });
  return evs;
}

}  // namespace

const WindowMetrics* RunMetrics::Window(const std::string& name) const {
  for (const auto& w : windows)
    if (w.name == name) return &w;
  return nullptr;
}

std::optional<double> RecoveryTime(const std::vector<control::Abc>& p, const std::vector<control::Abc>& p_ref,
                                   int x, std::size_t event, std::size_t a, std::size_t b, double band_pct,
                                   double floor_w, std::size_t cycle, double ts_s) {
  std::optional<std::size_t> last_out;  // last sample outside the band in [a, b)
  for (std::size_t k = b; k-- > a;) {
    const double band = std::max(band_pct / 100.0 * std::abs(p_ref[k][x]), floor_w);
    if (std::abs(p[k][x] - p_ref[k][x]) > band) {
      last_out = k;
      break;
    }
  }
  if (!last_out) return a > event ? static_cast<double>(a - event) * ts_s : 0.0;
  if (*last_out + cycle >= b) return std::nullopt;
  return static_cast<double>(*last_out + 1 - event) * ts_s;
}

MetricsAccumulator::MetricsAccumulator(const Scenario& sc, double ts_s, double f_n_hz, double v_n_rms)
    : sc_(sc), ts_(ts_s), f_n_(f_n_hz), v_n_(v_n_rms), meter_(ts_s, f_n_hz), f_ring_(meter_.samples_per_cycle(), 0.0) {
  const std::size_t n = static_cast<std::size_t>(sc.duration_s / ts_s) + 2;
  for (auto* v : {&t_, &f_, &f1c_, &fg_}) v->reserve(n);
  for (auto* v : {&p_, &q_, &irms_, &vrms_, &p_ref_, &q_ref_, &i_abs_}) v->reserve(n);
  seq_.reserve(n);
}

void MetricsAccumulator::Add(double t_s, const control::Abc& v, const control::Abc& i, double f_hz,
                             const control::Abc& p_ref_w) {
  Add(MetricsSample{t_s, v, i, f_hz, f_n_, p_ref_w, {0.0, 0.0, 0.0}});
}

void MetricsAccumulator::Add(const MetricsSample& s) {
  meter_.Add(s.v_pcc_v, s.i_inv_a);
  const std::size_t k = t_.size(), nc = f_ring_.size();
  f_sum_ += s.f_hz - (k >= nc ? f_ring_[k % nc] : 0.0);
  f_ring_[k % nc] = s.f_hz;
  if ((k + 1) % nc == 0) {  // re-sum once per cycle (floating-point drift)
    f_sum_ = 0.0;
    for (double f : f_ring_) f_sum_ += f;
  }
  t_.push_back(s.t_s);
  f_.push_back(s.f_hz);
  f1c_.push_back(f_sum_ / static_cast<double>(std::min(k + 1, nc)));
  fg_.push_back(s.f_grid_hz);
  p_.push_back(meter_.p_w());
  q_.push_back(meter_.q_var());
  irms_.push_back(meter_.i_rms_a());
  vrms_.push_back(meter_.v_rms_v());
  p_ref_.push_back(s.p_ref_w);
  q_ref_.push_back(s.q_ref_var);
  const control::Abc& i = s.i_inv_a;
  i_abs_.push_back({std::abs(i[0]), std::abs(i[1]), std::abs(i[2])});
  seq_.push_back(meter_.Sequences());
  if (s.t_s >= kStartupS)
    for (int x = 0; x < 3; ++x) i_inst_max_ = std::max(i_inst_max_, std::abs(i[x]));
}

std::size_t MetricsAccumulator::Index(double t) const {
  const long n = static_cast<long>(t_.size());
  return static_cast<std::size_t>(std::clamp(std::lround(t / ts_), 0L, n));
}

SequenceMetrics MetricsAccumulator::Sequence(std::size_t on, std::size_t a, std::size_t b) const {
  SequenceMetrics m;
  m.t0_s = static_cast<double>(a) * ts_;
  m.t1_s = static_cast<double>(b) * ts_;
  auto iq = [](const SequenceSample& s) {
    const double v = std::abs(s.v_pos);
    return v > 1e-9 ? std::imag(s.v_pos * std::conj(s.i_pos)) / v : 0.0;
  };
  auto id = [](const SequenceSample& s) {
    const double v = std::abs(s.v_pos);
    return v > 1e-9 ? std::real(s.v_pos * std::conj(s.i_pos)) / v : 0.0;
  };
  // Pre-fault means.
  const std::size_t p0 = std::min(Index(kStartupS), on);
  double vpos_pre = 0, iq_pre = 0, ineg_pre = 0;
  for (std::size_t k = p0; k < on; ++k) {
    vpos_pre += std::abs(seq_[k].v_pos);
    iq_pre += iq(seq_[k]);
    ineg_pre += std::abs(seq_[k].i_neg);
  }
  const double npre = static_cast<double>(std::max<std::size_t>(on - p0, 1));
  m.v_pos_pre_pu = vpos_pre / npre / v_n_;
  m.iq_pos_pre_a = iq_pre / npre;
  m.i_neg_pre_a = ineg_pre / npre;
  // Means over the fault window; the angle as a circular mean of unit vectors.
  Phasor rel{};
  double vneg = 0;
  for (std::size_t k = a; k < b; ++k) {
    const SequenceSample& s = seq_[k];
    m.v_pos_pu += std::abs(s.v_pos);
    vneg += std::abs(s.v_neg);
    m.i_pos_a += std::abs(s.i_pos);
    m.i_neg_a += std::abs(s.i_neg);
    m.iq_pos_a += iq(s);
    m.id_pos_a += id(s);
    const Phasor r = s.i_neg * std::conj(s.v_neg);
    if (std::abs(r) > 0) rel += r / std::abs(r);
  }
  const double n = static_cast<double>(std::max<std::size_t>(b - a, 1));
  m.v_pos_pu /= n * v_n_;
  m.v_neg_pu = vneg / (n * v_n_);
  m.i_pos_a /= n;
  m.i_neg_a /= n;
  m.iq_pos_a /= n;
  m.id_pos_a /= n;
  if (m.v_neg_pu >= 0.01 && std::abs(rel) > 0) m.i_neg_angle_deg = std::arg(rel) * 180.0 / kPi;
  // Response times: first sample from the onset with |delta| >= 90 % of the final delta.
  auto response = [&](auto value, double pre, double final_value) -> std::optional<double> {
    const double d = final_value - pre;
    if (std::abs(d) < 0.1) return std::nullopt;
    for (std::size_t k = on; k < b; ++k)
      if ((value(seq_[k]) - pre) / d >= 0.9) return static_cast<double>(k - on) * ts_;
    return std::nullopt;
  };
  m.iq_response_s = response(iq, m.iq_pos_pre_a, m.iq_pos_a);
  m.i_neg_response_s = response([](const SequenceSample& s) { return std::abs(s.i_neg); }, m.i_neg_pre_a, m.i_neg_a);
  return m;
}

RunMetrics MetricsAccumulator::Finish() const {
  RunMetrics m;
  const std::size_t n = t_.size();
  for (const Window& w : sc_.windows) {
    WindowMetrics wm;
    wm.name = w.name;
    wm.t0_s = w.t0_s;
    wm.t1_s = w.t1_s;
    const std::size_t a = Index(w.t0_s), b = std::min(Index(w.t1_s), n);
    wm.f_min_hz = std::numeric_limits<double>::infinity();
    wm.f_max_hz = -std::numeric_limits<double>::infinity();
    for (std::size_t k = a; k < b; ++k) {
      for (int x = 0; x < 3; ++x) {
        wm.p_mean_w[x] += p_[k][x];
        wm.q_mean_var[x] += q_[k][x];
        wm.i_rms_max_a[x] = std::max(wm.i_rms_max_a[x], irms_[k][x]);
        wm.i_peak_max_a[x] = std::max(wm.i_peak_max_a[x], i_abs_[k][x]);
      }
      wm.f_min_hz = std::min(wm.f_min_hz, f_[k]);
      wm.f_max_hz = std::max(wm.f_max_hz, f_[k]);
    }
    const double cnt = static_cast<double>(std::max<std::size_t>(b - a, 1));
    for (int x = 0; x < 3; ++x) {
      wm.p_mean_w[x] /= cnt;
      wm.q_mean_var[x] /= cnt;
    }
    m.windows.push_back(wm);
  }

  const std::vector<TimedEvent> evs = EventsInOrder(sc_);
  const std::size_t cycle = meter_.samples_per_cycle();
  for (std::size_t e = 0; e < evs.size(); ++e) {
    EventMetrics em;
    em.t_s = evs[e].t;
    em.kind = evs[e].kind;
    em.label = evs[e].label;
    const std::size_t a = Index(evs[e].t);
    const std::size_t b = e + 1 < evs.size() ? Index(evs[e + 1].t) : n;
    if (a < n) em.p_ref_w = p_ref_[std::min(a + 1, n - 1)];
    for (int x = 0; x < 3; ++x) em.recovery_s[x] = RecoveryTime(p_, p_ref_, x, a, a, b, 5.0, 1.0, cycle, ts_);
    const GridEvent* g = evs[e].grid;
    if (g && !g->clear && (g->residual_pu || g->phase_jump_deg)) {
      const std::size_t a3 = std::min(Index(evs[e].t + 3.0 / f_n_), b);
      if (a3 < b) em.sequence = Sequence(a, a3, b);
    }
    m.events.push_back(em);
  }

  m.f_min_hz = std::numeric_limits<double>::infinity();
  m.f_max_hz = -std::numeric_limits<double>::infinity();
  for (std::size_t k = Index(kStartupS); k < n; ++k) {
    for (int x = 0; x < 3; ++x) m.i_rms_max_a[x] = std::max(m.i_rms_max_a[x], irms_[k][x]);
    m.f_min_hz = std::min(m.f_min_hz, f_[k]);
    m.f_max_hz = std::max(m.f_max_hz, f_[k]);
  }
  m.i_inst_max_a = i_inst_max_;
  return m;
}

}  // namespace svoc::sim
