#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace svoc::sim {

namespace {
constexpr double kStartupS = 0.3;  // synchronisation + setpoint ramp from zero
}

const WindowMetrics* RunMetrics::Window(const std::string& name) const {
  for (const auto& w : windows)
    if (w.name == name) return &w;
  return nullptr;
}

CycleMeter::CycleMeter(double ts_s, double f_n_hz)
    : n_(static_cast<std::size_t>(std::lround(1.0 / (f_n_hz * ts_s)))),
      quarter_(static_cast<std::size_t>(std::lround(0.25 / (f_n_hz * ts_s)))),
      v_(n_ + quarter_ + 1),
      pi_(n_),
      qi_(n_),
      ii_(n_) {}

void CycleMeter::Add(const control::Abc& v, const control::Abc& i) {
  const std::size_t nv = v_.size();
  const std::size_t k = count_;
  v_[k % nv] = v;
  const std::array<double, 3>& v_delayed = v_[(k + nv - quarter_) % nv];  // v(t - T/4)
  const std::size_t slot = k % n_;
  for (int x = 0; x < 3; ++x) {
    const double pk = v[x] * i[x];
    const double qk = k >= quarter_ ? v_delayed[x] * i[x] : 0.0;
    const double ik = i[x] * i[x];
    if (k >= n_) {
      sp_[x] -= pi_[slot][x];
      sq_[x] -= qi_[slot][x];
      si_[x] -= ii_[slot][x];
    }
    pi_[slot][x] = pk;
    qi_[slot][x] = qk;
    ii_[slot][x] = ik;
    sp_[x] += pk;
    sq_[x] += qk;
    si_[x] += ik;
    const double n = static_cast<double>(std::min(k + 1, n_));
    p_[x] = sp_[x] / n;
    q_[x] = sq_[x] / n;
    irms_[x] = std::sqrt(std::max(si_[x], 0.0) / n);
  }
  ++count_;
  // Re-sum exactly once per cycle to stop floating-point drift of the running sums.
  if (count_ % n_ == 0) {
    sp_ = sq_ = si_ = {0, 0, 0};
    for (std::size_t s = 0; s < n_; ++s)
      for (int x = 0; x < 3; ++x) {
        sp_[x] += pi_[s][x];
        sq_[x] += qi_[s][x];
        si_[x] += ii_[s][x];
      }
  }
  head_ = count_;
}

MetricsAccumulator::MetricsAccumulator(const Scenario& sc, double ts_s, double f_n_hz)
    : sc_(sc), ts_(ts_s), meter_(ts_s, f_n_hz) {
  const std::size_t n = static_cast<std::size_t>(sc.duration_s / ts_s) + 2;
  t_.reserve(n);
  f_.reserve(n);
  p_.reserve(n);
  q_.reserve(n);
  irms_.reserve(n);
  p_ref_.reserve(n);
  i_abs_.reserve(n);
}

void MetricsAccumulator::Add(double t_s, const control::Abc& v, const control::Abc& i, double f_hz,
                             const control::Abc& p_ref_w) {
  meter_.Add(v, i);
  t_.push_back(t_s);
  f_.push_back(f_hz);
  p_.push_back(meter_.p_w());
  q_.push_back(meter_.q_var());
  irms_.push_back(meter_.i_rms_a());
  p_ref_.push_back(p_ref_w);
  i_abs_.push_back({std::abs(i[0]), std::abs(i[1]), std::abs(i[2])});
  if (t_s >= kStartupS)
    for (int x = 0; x < 3; ++x) i_inst_max_ = std::max(i_inst_max_, std::abs(i[x]));
}

RunMetrics MetricsAccumulator::Finish() const {
  RunMetrics m;
  const std::size_t n = t_.size();
  auto index_of = [&](double t) {
    return static_cast<std::size_t>(std::clamp(std::lround(t / ts_), 0L, static_cast<long>(n)));
  };
  for (const Window& w : sc_.windows) {
    WindowMetrics wm;
    wm.name = w.name;
    wm.t0_s = w.t0_s;
    wm.t1_s = w.t1_s;
    const std::size_t a = index_of(w.t0_s), b = std::min(index_of(w.t1_s), n);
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

  // Events in time order, each ending at the next one (or the end of the run).
  struct Ev {
    double t;
    std::string kind, label;
  };
  std::vector<Ev> evs;
  for (const auto& s : sc_.setpoints) evs.push_back({s.t_s, "setpoint", "setpoint change"});
  for (const auto& g : sc_.grid) evs.push_back({g.t_s, "grid", g.label});
  std::stable_sort(evs.begin(), evs.end(), [](const Ev& a, const Ev& b) { return a.t < b.t; });
  const std::size_t cycle = static_cast<std::size_t>(std::lround(0.02 / ts_));
  for (std::size_t e = 0; e < evs.size(); ++e) {
    EventMetrics em;
    em.t_s = evs[e].t;
    em.kind = evs[e].kind;
    em.label = evs[e].label;
    const std::size_t a = index_of(evs[e].t);
    const std::size_t b = e + 1 < evs.size() ? index_of(evs[e + 1].t) : n;
    if (a < n) em.p_ref_w = p_ref_[std::min(a + 1, n - 1)];
    for (int x = 0; x < 3; ++x) {
      // Last sample outside the band in [a, b).
      std::optional<std::size_t> last_out;
      for (std::size_t k = b; k-- > a;) {
        const double band = std::max(0.05 * std::abs(p_ref_[k][x]), 1.0);
        if (std::abs(p_[k][x] - p_ref_[k][x]) > band) {
          last_out = k;
          break;
        }
      }
      if (!last_out) {
        em.recovery_s[x] = 0.0;
      } else if (*last_out + cycle < b) {
        em.recovery_s[x] = static_cast<double>(*last_out + 1 - a) * ts_;
      }
    }
    m.events.push_back(em);
  }

  m.f_min_hz = std::numeric_limits<double>::infinity();
  m.f_max_hz = -std::numeric_limits<double>::infinity();
  for (std::size_t k = index_of(kStartupS); k < n; ++k) {
    for (int x = 0; x < 3; ++x) m.i_rms_max_a[x] = std::max(m.i_rms_max_a[x], irms_[k][x]);
    m.f_min_hz = std::min(m.f_min_hz, f_[k]);
    m.f_max_hz = std::max(m.f_max_hz, f_[k]);
  }
  m.i_inst_max_a = i_inst_max_;
  return m;
}

}  // namespace svoc::sim
