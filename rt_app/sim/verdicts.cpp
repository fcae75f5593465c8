#include "rt_app/sim/verdicts.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rt_app/scenario/scenario.hpp"

namespace svoc::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kPhaseName[3] = {"a", "b", "c"};

std::string PhaseSetName(const std::array<bool, 3>& p) {
  std::string s;
  for (int x = 0; x < 3; ++x)
    if (p[x]) s += kPhaseName[x];
  return s;
}

struct Span {
  std::size_t a = 0, b = 0;  // [a, b) sample indices
};

// Tracks the worst value of a window (largest by default) and where it occurred.
struct Worst {
  double value = -std::numeric_limits<double>::infinity();
  std::size_t k = 0, n = 0;
  void Take(double v, std::size_t at) {
    ++n;
    if (v > value) {
      value = v;
      k = at;
    }
  }
};

class Evaluator {
 public:
  Evaluator(const MetricsAccumulator& acc, const JudgeContext& ctx) : acc_(acc), ctx_(ctx) {}

  void Run(const Criterion& c, std::vector<Verdict>* out) {
    for (const WindowInstance& w : ResolveWindows(c, acc_.scenario())) {
      const Span s{acc_.Index(w.t0_s), std::min(acc_.Index(w.t1_s), acc_.t_s().size())};
      switch (c.check) {
        case CheckKind::kFBand:
        case CheckKind::kSync:
          out->push_back(Frequency(c, w, s));
          break;
        case CheckKind::kPDeviation:
        case CheckKind::kPLoss:
          if (w.phases[0] || w.phases[1] || w.phases[2]) out->push_back(PhaseGroup(c, w, s));
          break;
        case CheckKind::kTrip:
          break;
        default:
          for (int x = 0; x < 3; ++x)
            if (w.phases[x]) out->push_back(PerPhase(c, w, s, x));
      }
    }
  }

  Verdict Base(const Criterion& c, const WindowInstance& w, const std::string& phase) const {
    Verdict v;
    v.criterion = c.name;
    v.label = c.label;
    v.check = CheckName(c.check);
    v.window = w.label;
    v.phase = phase;
    v.t0_s = w.t0_s;
    v.t1_s = w.t1_s;
    v.judged = !c.report_only;
    v.op = "<=";
    return v;
  }

  void Finish(Verdict* v, const Worst& w, double limit, const char* unit) const {
    v->n = w.n;
    v->limit = limit;
    v->unit = unit;
    if (w.n == 0) {
      v->detail = "nothing to judge in the window";
      return;
    }
    v->value = w.value;
    v->t_worst_s = static_cast<double>(w.k) * acc_.ts_s();
    v->ok = v->op == "<=" ? w.value <= limit : (v->op == ">=" ? w.value >= limit : w.value > limit);
  }

  Verdict PerPhase(const Criterion& c, const WindowInstance& w, const Span& s, int x) const {
    Verdict v = Base(c, w, kPhaseName[x]);
    switch (c.check) {
      case CheckKind::kPBand: PBand(c, s, x, &v); break;
      case CheckKind::kQBand: QBand(c, s, x, &v); break;
      case CheckKind::kIRmsMax: MaxOf(acc_.i_rms_a(), s, x, Limit(c), "A", &v); break;
      case CheckKind::kIPeakMax: MaxOf(acc_.i_abs_a(), s, x, Limit(c), "A", &v); break;
      case CheckKind::kRecovery: Recovery(c, w, s, x, &v); break;
      case CheckKind::kPVariation: PVariation(c, s, x, &v); break;
      case CheckKind::kRating: Rating(c, s, x, &v); break;
      case CheckKind::kQChange:
      case CheckKind::kPChange:
      case CheckKind::kQMean: MeanChange(c, s, x, &v); break;
      case CheckKind::kOvershoot: Overshoot(c, w, s, x, &v); break;
      default: break;
    }
    return v;
  }

 private:
  double Limit(const Criterion& c) const {
    switch (c.scale) {
      case LimitScale::kImax: return c.limit * ctx_.i_max_rms_a;
      case LimitScale::kImaxPeak: return c.limit * std::sqrt(2.0) * ctx_.i_max_rms_a;
      case LimitScale::kAbsolute: break;
    }
    return c.limit;
  }

  static double Mean(const std::vector<control::Abc>& y, const Span& s, int x) {
    double sum = 0.0;
    for (std::size_t k = s.a; k < s.b; ++k) sum += y[k][x];
    return s.b > s.a ? sum / static_cast<double>(s.b - s.a) : kNaN;
  }

  void MaxOf(const std::vector<control::Abc>& y, const Span& s, int x, double limit, const char* unit,
             Verdict* v) const {
    Worst w;
    for (std::size_t k = s.a; k < s.b; ++k) w.Take(y[k][x], k);
    Finish(v, w, limit, unit);
  }

  // |P - ref| (W, or % of |ref| with a floor of 1 W) at every one-cycle value, or of the means.
  void PBand(const Criterion& c, const Span& s, int x, Verdict* v) const {
    const auto& p = acc_.p_w();
    const auto& ref = acc_.p_ref_w();
    auto dev = [&](double pv, double r) {
      const double d = std::abs(pv - r);
      return c.relative ? 100.0 * d / std::max(std::abs(r), 1.0) : d;
    };
    Worst w;
    if (c.statistic == Statistic::kMean) {
      if (s.b > s.a) w.Take(dev(Mean(p, s, x), c.ref_value ? *c.ref_value : Mean(ref, s, x)), s.a);
      w.n = s.b - s.a;
    } else {
      for (std::size_t k = s.a; k < s.b; ++k) w.Take(dev(p[k][x], c.ref_value ? *c.ref_value : ref[k][x]), k);
    }
    Finish(v, w, c.limit, c.relative ? "%" : "W");
  }

  // |Q - Q*| (var), only at samples where the PCC voltage is within the band if one is given.
  void QBand(const Criterion& c, const Span& s, int x, Verdict* v) const {
    const auto& q = acc_.q_var();
    const auto& ref = acc_.q_ref_var();
    const auto& vr = acc_.v_rms_v();
    auto in_band = [&](std::size_t k) {
      return !c.v_within_pct || std::abs(vr[k][x] / acc_.v_n_rms() - 1.0) <= *c.v_within_pct / 100.0;
    };
    Worst w;
    if (c.statistic == Statistic::kMean) {
      double sq = 0, sr = 0;
      std::size_t n = 0;
      for (std::size_t k = s.a; k < s.b; ++k)
        if (in_band(k)) {
          sq += q[k][x];
          sr += c.ref_value ? *c.ref_value : ref[k][x];
          ++n;
        }
      if (n > 0) w.Take(std::abs(sq - sr) / static_cast<double>(n), s.a);
      w.n = n;
    } else {
      for (std::size_t k = s.a; k < s.b; ++k)
        if (in_band(k)) w.Take(std::abs(q[k][x] - (c.ref_value ? *c.ref_value : ref[k][x])), k);
    }
    if (c.v_within_pct && w.n == 0) {
      v->n = 0;
      v->limit = c.limit;
      v->unit = "var";
      v->detail = "not judged: the PCC voltage was never within the band";
      return;
    }
    Finish(v, w, c.limit, "var");
  }

  void Recovery(const Criterion& c, const WindowInstance& wi, const Span& s, int x, Verdict* v) const {
    const std::size_t cycle = acc_.meter().samples_per_cycle();
    const std::size_t ev = std::min(acc_.Index(wi.event_t_s), s.a);
    const auto r = RecoveryTime(acc_.p_w(), acc_.p_ref_w(), x, ev, s.a, s.b, c.band_pct, 1.0, cycle, acc_.ts_s());
    v->limit = c.limit;
    v->unit = "s";
    v->n = s.b - s.a;
    if (!r) {
      v->ok = false;
      v->detail = "never recovered (outside the band within the window's last cycle)";
      return;
    }
    v->value = *r;
    v->t_worst_s = wi.event_t_s + *r;
    v->ok = *r <= c.limit;
  }

  void PVariation(const Criterion& c, const Span& s, int x, Verdict* v) const {
    const auto& p = acc_.p_w();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::size_t at = s.a;
    for (std::size_t k = s.a; k < s.b; ++k) {
      lo = std::min(lo, p[k][x]);
      if (p[k][x] > hi) {
        hi = p[k][x];
        at = k;
      }
    }
    Worst w;
    if (s.b > s.a) w.Take(hi - lo, at);
    w.n = s.b - s.a;
    Finish(v, w, c.limit, "W");
  }

  void Rating(const Criterion& c, const Span& s, int x, Verdict* v) const {
    const auto& p = acc_.p_w();
    const auto& q = acc_.q_var();
    Worst w;
    for (std::size_t k = s.a; k < s.b; ++k) w.Take(std::hypot(p[k][x], q[k][x]), k);
    Finish(v, w, (1.0 + c.limit / 100.0) * ctx_.s_rated_va / 3.0, "VA");
  }

  Span NamedSpan(const std::string& name) const {
    for (const Window& w : acc_.scenario().windows)
      if (w.name == name) return {acc_.Index(w.t0_s), std::min(acc_.Index(w.t1_s), acc_.t_s().size())};
    return {};
  }

  // Means of a window, against a reference window (q_change, p_change) or alone (q_mean).
  void MeanChange(const Criterion& c, const Span& s, int x, Verdict* v) const {
    Worst w;
    w.n = s.b - s.a;
    const char* unit = "var";
    if (c.check == CheckKind::kQMean) {
      v->op = ">=";
      if (s.b > s.a) w.Take(Mean(acc_.q_var(), s, x), s.a);
    } else if (c.check == CheckKind::kQChange) {
      v->op = c.at_least ? ">=" : "<=";
      const double d = Mean(acc_.q_var(), s, x) - Mean(acc_.q_var(), NamedSpan(c.reference), x);
      if (s.b > s.a) w.Take(c.at_least ? d : std::abs(d), s.a);
    } else {
      unit = "%";
      const double ref = Mean(acc_.p_w(), NamedSpan(c.reference), x);
      const double d = 100.0 * std::abs(Mean(acc_.p_w(), s, x) - ref) / std::max(std::abs(ref), 1.0);
      if (s.b > s.a) w.Take(d, s.a);
    }
    w.n = s.b - s.a;
    Finish(v, w, c.limit, unit);
    if (std::isnan(v->value) && w.n > 0) v->ok = false;
  }

  void Overshoot(const Criterion& c, const WindowInstance& wi, const Span& s, int x, Verdict* v) const {
    const auto& ref = acc_.p_ref_w();
    const std::size_t ev = acc_.Index(wi.event_t_s), n = ref.size();
    const double p0 = ref[ev > 0 ? std::min(ev - 1, n - 1) : 0][x];
    const double p1 = ref[std::min(ev + 1, n - 1)][x];
    v->limit = c.limit;
    v->unit = "%";
    if (std::abs(p1 - p0) < 1.0) {
      v->detail = "no step on this phase";
      return;
    }
    Worst w;
    const double dir = p1 > p0 ? 1.0 : -1.0;
    for (std::size_t k = s.a; k < s.b; ++k) w.Take(100.0 * dir * (acc_.p_w()[k][x] - p1) / std::abs(p1 - p0), k);
    Finish(v, w, c.limit, "%");
  }

  Verdict Frequency(const Criterion& c, const WindowInstance& wi, const Span& s) const {
    Verdict v = Base(c, wi, "");
    const auto& f = acc_.f_cycle_hz();
    Worst w;
    for (std::size_t k = s.a; k < s.b; ++k) {
      const double ref = c.check == CheckKind::kSync ? acc_.f_grid_hz()[k] : acc_.f_n_hz();
      w.Take(std::abs(f[k] - ref), k);
    }
    Finish(&v, w, c.limit, "Hz");
    return v;
  }

  Verdict PhaseGroup(const Criterion& c, const WindowInstance& wi, const Span& s) const {
    Verdict v = Base(c, wi, PhaseSetName(wi.phases));
    v.op = ">";
    double sp = 0, sr = 0, worst = 0;
    for (int x = 0; x < 3; ++x) {
      if (!wi.phases[x]) continue;
      const double p = Mean(acc_.p_w(), s, x), r = Mean(acc_.p_ref_w(), s, x);
      sp += p;
      sr += r;
      worst = std::max(worst, 100.0 * std::abs(p - r) / std::max(std::abs(r), 1.0));
    }
    Worst w;
    if (s.b > s.a) w.Take(c.check == CheckKind::kPLoss ? 100.0 * (sr - sp) / std::max(std::abs(sr), 1.0) : worst, s.a);
    w.n = s.b - s.a;
    Finish(&v, w, c.limit, "%");
    return v;
  }

  const MetricsAccumulator& acc_;
  const JudgeContext& ctx_;
};

bool Applies(const Criterion& c, const std::string& controller) {
  return c.controllers.empty() ||
         std::find(c.controllers.begin(), c.controllers.end(), controller) != c.controllers.end();
}

Verdict TripVerdict(const Criterion* c, const JudgeContext& ctx, double duration_s) {
  Verdict v;
  v.criterion = c ? c->name : "no_trip";
  v.label = c ? c->label : "no protection trip (the default rule: the scenario expects none)";
  v.check = "trip";
  v.window = "run";
  v.t0_s = 0.0;
  v.t1_s = duration_s;
  v.judged = !c || !c->report_only;
  const std::string expect = c ? c->expect : "none";
  v.unit = 's';  // a char, not "s": GCC 12 -O3 takes assigning that literal for an overlapping memcpy (-Wrestrict)
  v.detail = "expect " + expect;
  if (!ctx.trips.empty()) {
    v.value = ctx.trips.front().t_s;
    v.t_worst_s = v.value;
    v.detail += "; " + ctx.trips.front().detail;
  }
  if (expect == "none") {
    v.ok = ctx.trips.empty();
  } else {
    v.ok = std::any_of(ctx.trips.begin(), ctx.trips.end(),
                       [&](const TripRecord& t) { return expect == "any" || t.cause == expect; });
    if (ctx.trips.empty()) v.detail += "; no trip happened";
  }
  return v;
}

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

TripRecord MakeTripRecord(const control::TripInfo& t, double ts_s) {
  TripRecord r;
  r.cause = control::TripCauseName(t.cause);
  r.phase = t.phase;
  r.sample = t.sample;
  r.t_s = static_cast<double>(t.sample) * ts_s;
  r.value = t.value;
  r.limit = t.limit;
  r.detail = control::Describe(t);
  return r;
}

std::vector<Verdict> Judge(const MetricsAccumulator& acc, const JudgeContext& ctx) {
  std::vector<Verdict> out;
  Evaluator ev(acc, ctx);
  const Scenario& sc = acc.scenario();
  bool trip_rule = false;
  for (const Criterion& c : sc.acceptance) {
    if (!Applies(c, ctx.controller)) continue;
    if (c.check == CheckKind::kTrip) {
      trip_rule = true;
      out.push_back(TripVerdict(&c, ctx, sc.duration_s));
    } else {
      ev.Run(c, &out);
    }
  }
  if (!trip_rule) out.push_back(TripVerdict(nullptr, ctx, sc.duration_s));
  return out;
}

bool RunOk(bool completed, const std::vector<Verdict>& verdicts) {
  if (!completed) return false;
  return std::all_of(verdicts.begin(), verdicts.end(), [](const Verdict& v) { return !v.judged || v.ok; });
}

std::string FailureLine(const Verdict& v) {
  std::string s = "FAIL " + v.criterion + " (" + v.check + ")";
  if (!v.phase.empty()) s += " phase " + v.phase;
  s += " " + v.window + " [" + Num(v.t0_s) + ", " + Num(v.t1_s) + ") s: ";
  if (std::isnan(v.value)) {
    s += v.detail;
  } else if (v.check == "trip") {
    s += v.detail;
  } else {
    const char* inv = v.op == "<=" ? " > " : (v.op == ">=" ? " < " : " <= ");
    s += Num(v.value) + " " + v.unit + inv + Num(v.limit) + " " + v.unit;
    if (!std::isnan(v.t_worst_s)) s += " at t = " + Num(v.t_worst_s) + " s";
  }
  return s;
}

}  // namespace svoc::sim
