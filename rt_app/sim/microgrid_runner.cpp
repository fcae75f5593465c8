#include "rt_app/sim/microgrid_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <cstdio>
#include <numbers>

#include <nlohmann/json.hpp>

#include "rt_app/config/config_reader.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/output/stop_signal.hpp"
#include "rt_app/sim/run_loop.hpp"
#include "rt_app/sim/setpoint_player.hpp"
#include "rt_app/sim/timeseries.hpp"

namespace svoc::sim {

namespace {

// The bus, sample by sample: one-cycle rms per phase, the one-cycle frequency of the positive
// sequence (the rotation of its one-cycle DFT phasor over the last cycle), the breaker state.
class BusSeries {
 public:
  BusSeries(double ts, double f_n) : ts_(ts), f_n_(f_n), meter_(ts, f_n), ring_(meter_.samples_per_cycle(), 0.0) {}
  void Add(double t, const plant::NetworkMeasurements& m) {
    meter_.Add(m.v_bus_v, control::Abc{0.0, 0.0, 0.0});
    const double ang = std::arg(meter_.Sequences().v_pos);
    if (k_ > 0) {
      double d = ang - last_;
      if (d > std::numbers::pi) d -= 2.0 * std::numbers::pi;
      if (d < -std::numbers::pi) d += 2.0 * std::numbers::pi;
      unwrapped_ += d;
    }
    last_ = ang;
    const std::size_t n = ring_.size();
    const double old = ring_[k_ % n];
    ring_[k_ % n] = unwrapped_;
    ++k_;
    t_.push_back(t);
    vrms_.push_back(meter_.v_rms_v());
    f_.push_back(k_ > n ? f_n_ + (unwrapped_ - old) / (2.0 * std::numbers::pi * static_cast<double>(n) * ts_) : f_n_);
    closed_.push_back(m.breaker_closed);
  }
  std::size_t Index(double t) const {
    const auto i = static_cast<std::size_t>(std::max(0.0, std::ceil(t / ts_ - 1e-9)));
    return std::min(i, t_.size());
  }
  std::vector<double> t_, f_;
  std::vector<control::Abc> vrms_;
  std::vector<bool> closed_;

 private:
  double ts_, f_n_;
  CycleMeter meter_;
  std::vector<double> ring_;
  std::size_t k_ = 0;
  double unwrapped_ = 0.0, last_ = 0.0;
};

double MeanTotal(const std::vector<control::Abc>& s, std::size_t a, std::size_t b) {
  double sum = 0.0;
  for (std::size_t i = a; i < b; ++i) sum += s[i][0] + s[i][1] + s[i][2];
  return b > a ? sum / static_cast<double>(b - a) : 0.0;
}

BusWindowMetrics BusWindow(const std::string& name, double t0, double t1, const BusSeries& bus,
                           const std::vector<MetricsAccumulator>& acc, const std::vector<double>& rating) {
  BusWindowMetrics w;
  w.name = name;
  w.t0_s = t0;
  w.t1_s = t1;
  const std::size_t a = bus.Index(t0), b = std::max(bus.Index(t1), a);
  if (b == a) return w;
  w.v_rms_min_v = {1e300, 1e300, 1e300};
  w.f_min_hz = 1e300;
  w.f_max_hz = -1e300;
  std::size_t closed = 0;
  for (std::size_t i = a; i < b; ++i) {
    for (int x = 0; x < 3; ++x) {
      w.v_rms_min_v[x] = std::min(w.v_rms_min_v[x], bus.vrms_[i][x]);
      w.v_rms_max_v[x] = std::max(w.v_rms_max_v[x], bus.vrms_[i][x]);
      w.v_rms_mean_v[x] += bus.vrms_[i][x] / static_cast<double>(b - a);
    }
    w.f_min_hz = std::min(w.f_min_hz, bus.f_[i]);
    w.f_max_hz = std::max(w.f_max_hz, bus.f_[i]);
    w.f_mean_hz += bus.f_[i] / static_cast<double>(b - a);
    closed += bus.closed_[i] ? 1 : 0;
  }
  w.breaker_closed_start = bus.closed_[a];
  w.breaker_closed_end = bus.closed_[b - 1];
  w.breaker_closed_fraction = static_cast<double>(closed) / static_cast<double>(b - a);
  double p_tot = 0.0, q_tot = 0.0, s_tot = 0.0;
  for (std::size_t k = 0; k < acc.size(); ++k) {
    w.p_w.push_back(MeanTotal(acc[k].p_w(), a, b));
    w.q_var.push_back(MeanTotal(acc[k].q_var(), a, b));
    p_tot += w.p_w.back();
    q_tot += w.q_var.back();
    s_tot += rating[k];
  }
  for (std::size_t k = 0; k < acc.size(); ++k) {
    const double rs = rating[k] / s_tot;
    w.rating_share.push_back(rs);
    w.p_share.push_back(p_tot != 0.0 ? w.p_w[k] / p_tot : 0.0);
    w.q_share.push_back(q_tot != 0.0 ? w.q_var[k] / q_tot : 0.0);
    w.p_share_err_pct.push_back(100.0 * (w.p_share.back() / rs - 1.0));
    w.q_share_err_pct.push_back(100.0 * (w.q_share.back() / rs - 1.0));
  }
  return w;
}

// ---- bus-level acceptance (acceptance.hpp IsBusCheck): one verdict per criterion x window (x phase) --
struct BusJudge {
  const BusSeries& bus;
  const std::vector<MetricsAccumulator>& acc;
  const std::vector<double>& rating;
  double v_n, ts;

  static Verdict Base(const Criterion& c, const WindowInstance& w, const std::string& phase, const char* op,
                      double limit, const char* unit) {
    Verdict v;
    v.criterion = c.name;
    v.label = c.label;
    v.check = CheckName(c.check);
    v.window = w.label;
    v.phase = phase;
    v.t0_s = w.t0_s;
    v.t1_s = w.t1_s;
    v.judged = !c.report_only;
    v.op = op;
    v.limit = limit;
    v.unit = unit;
    return v;
  }
  static void Decide(Verdict* v, double value, std::size_t n, std::optional<double> t_worst) {
    v->n = n;
    if (n == 0) {
      v->ok = false;
      v->detail = "nothing to judge in the window";
      return;
    }
    v->value = value;
    if (t_worst) v->t_worst_s = *t_worst;
    v->ok = v->op == "<=" ? value <= v->limit : value >= v->limit;
  }

  void VBand(const Criterion& c, const WindowInstance& w, std::size_t a, std::size_t b, std::vector<Verdict>* out) const {
    for (int x = 0; x < 3; ++x) {
      if (!w.phases[x]) continue;
      Verdict v = Base(c, w, std::string(1, char('a' + x)), "<=", c.limit, "%");
      double worst = -1.0;
      std::size_t at = a;
      for (std::size_t i = a; i < b; ++i) {
        const double d = 100.0 * std::abs(bus.vrms_[i][x] / v_n - 1.0);
        if (d > worst) {
          worst = d;
          at = i;
        }
      }
      Decide(&v, worst, b - a, bus.t_.empty() || b == a ? std::nullopt : std::optional<double>(bus.t_[at]));
      out->push_back(v);
    }
  }
  void FBand(const Criterion& c, const WindowInstance& w, std::size_t a, std::size_t b, std::vector<Verdict>* out) const {
    std::size_t lo = a, hi = a;
    for (std::size_t i = a; i < b; ++i) {
      if (bus.f_[i] < bus.f_[lo]) lo = i;
      if (bus.f_[i] > bus.f_[hi]) hi = i;
    }
    Verdict vl = Base(c, w, "", ">=", c.limit_min, "Hz"), vh = Base(c, w, "", "<=", c.limit, "Hz");
    vl.detail = "lowest bus frequency";
    vh.detail = "highest bus frequency";
    Decide(&vl, b > a ? bus.f_[lo] : 0.0, b - a, b > a ? std::optional<double>(bus.t_[lo]) : std::nullopt);
    Decide(&vh, b > a ? bus.f_[hi] : 0.0, b - a, b > a ? std::optional<double>(bus.t_[hi]) : std::nullopt);
    out->push_back(vl);
    out->push_back(vh);
  }
  // From the window's start: the time after which every selected phase stays within +-band_pct of Vn.
  void VRecovery(const Criterion& c, const WindowInstance& w, std::size_t a, std::size_t b, std::vector<Verdict>* out) const {
    Verdict v = Base(c, w, "", "<=", c.limit, "s");
    std::optional<std::size_t> last_out;
    for (std::size_t i = a; i < b; ++i)
      for (int x = 0; x < 3; ++x)
        if (w.phases[x] && std::abs(bus.vrms_[i][x] / v_n - 1.0) > c.band_pct / 100.0) last_out = i;
    const auto cycle = static_cast<std::size_t>(std::lround(1.0 / (50.0 * ts)));
    if (b > a && last_out && *last_out + cycle >= b) {
      v.n = b - a;
      v.ok = false;
      v.detail = "never recovered: outside +-" + std::to_string(c.band_pct) + " % of Vn within the window's last cycle";
    } else {
      Decide(&v, last_out ? bus.t_[*last_out + 1] - w.t0_s : 0.0, b - a, std::nullopt);
    }
    out->push_back(v);
  }
  void Share(const Criterion& c, const WindowInstance& w, std::vector<Verdict>* out) const {
    const BusWindowMetrics m = BusWindow(w.label, w.t0_s, w.t1_s, bus, acc, rating);
    const std::vector<double>& err = c.check == CheckKind::kPShare ? m.p_share_err_pct : m.q_share_err_pct;
    const std::vector<double>& share = c.check == CheckKind::kPShare ? m.p_share : m.q_share;
    Verdict v = Base(c, w, "", "<=", c.limit, "%");
    std::size_t k_worst = 0;
    for (std::size_t k = 0; k < err.size(); ++k)
      if (std::abs(err[k]) > std::abs(err[k_worst])) k_worst = k;
    const std::size_t a = bus.Index(w.t0_s), b = std::max(bus.Index(w.t1_s), a);
    Decide(&v, err.empty() ? 0.0 : std::abs(err[k_worst]), err.empty() ? 0 : b - a, std::nullopt);
    if (!err.empty()) {
      char d[160];
      std::snprintf(d, sizeof d, "inverter %zu: share %.4f of the window mean, its rating share %.4f", k_worst + 1,
                    share[k_worst], m.rating_share[k_worst]);
      v.detail = d;
    }
    out->push_back(v);
  }
  void Breaker(const Criterion& c, const WindowInstance& w, std::size_t a, std::size_t b, std::vector<Verdict>* out) const {
    Verdict v = Base(c, w, "", "<=", 0.0, "%");
    const bool want_closed = c.expect == "closed";
    std::size_t other = 0;
    for (std::size_t i = a; i < b; ++i) other += bus.closed_[i] != want_closed ? 1 : 0;
    Decide(&v, b > a ? 100.0 * static_cast<double>(other) / static_cast<double>(b - a) : 0.0, b - a, std::nullopt);
    v.detail = "expect " + c.expect + " throughout; the value is the % of the window in the other state";
    out->push_back(v);
  }

  void Run(const Criterion& c, const Scenario& sc, std::vector<Verdict>* out) const {
    for (const WindowInstance& w : ResolveWindows(c, sc)) {
      const std::size_t a = bus.Index(w.t0_s), b = std::max(std::min(bus.Index(w.t1_s), bus.t_.size()), a);
      switch (c.check) {
        case CheckKind::kBusVBand: VBand(c, w, a, b, out); break;
        case CheckKind::kBusFBand: FBand(c, w, a, b, out); break;
        case CheckKind::kBusVRecovery: VRecovery(c, w, a, b, out); break;
        case CheckKind::kPShare:
        case CheckKind::kQShare: Share(c, w, out); break;
        case CheckKind::kBreaker: Breaker(c, w, a, b, out); break;
        default: break;
      }
    }
  }
};

std::vector<Verdict> JudgeBus(const Scenario& sc, const std::string& controller, const BusJudge& j) {
  std::vector<Verdict> out;
  for (const Criterion& c : sc.acceptance) {
    if (!IsBusCheck(c.check)) continue;
    if (!c.controllers.empty() && std::find(c.controllers.begin(), c.controllers.end(), controller) == c.controllers.end())
      continue;
    j.Run(c, sc, &out);
  }
  return out;
}

// The time of the next breaker / load-step event after t (or the end).
double NextEventAfter(const Scenario& sc, double t) {
  double next = sc.duration_s;
  for (const auto& e : sc.microgrid.breaker)
    if (e.t_s > t + 1e-9) next = std::min(next, e.t_s);
  for (const auto& e : sc.microgrid.load_steps)
    if (e.t_s > t + 1e-9) next = std::min(next, e.t_s);
  return next;
}

LoadStepMetrics LoadStep(const LoadStepRecord& rec, const Scenario& sc, const BusSeries& bus, double v_n) {
  LoadStepMetrics m;
  m.record = rec;
  const std::size_t a = bus.Index(rec.t_s), b = bus.Index(NextEventAfter(sc, rec.t_s));
  if (b <= a) return m;
  m.v_min_pu = 1e300;
  std::size_t last_out = a;
  bool any_out = false;
  for (std::size_t i = a; i < b; ++i) {
    for (int x = 0; x < 3; ++x) {
      const double pu = bus.vrms_[i][x] / v_n;
      m.v_min_pu = std::min(m.v_min_pu, pu);
      m.v_max_pu = std::max(m.v_max_pu, pu);
      if (std::abs(pu - 1.0) > 0.05) {
        last_out = i;
        any_out = true;
      }
    }
  }
  const std::size_t cycle = static_cast<std::size_t>(std::lround(1.0 / (50.0 * (bus.t_.size() > 1 ? bus.t_[1] - bus.t_[0] : 50e-6))));
  if (!any_out) m.v_recovery_s = 0.0;
  else if (last_out + cycle < b) m.v_recovery_s = bus.t_[last_out + 1] - rec.t_s;
  return m;
}

}  // namespace

namespace {

// timeseries.csv of a microgrid run (README "Microgrid runs"): the bus and every inverter, at every
// csv_decimate-th sample; written whole at the end.
class MicrogridCsv {
 public:
  MicrogridCsv(std::size_t n_inv, int decimate) : decimate_(static_cast<std::uint64_t>(std::max(decimate, 1))) {
    text_ = "t_s,v_bus_rms_a,v_bus_rms_b,v_bus_rms_c,f_bus_hz,breaker_closed";
    for (std::size_t k = 1; k <= n_inv; ++k) {
      const std::string s = std::to_string(k);
      text_ += ",p_w_" + s + ",q_var_" + s + ",i_rms_max_a_" + s + ",f_osc_hz_" + s + ",limiting_" + s +
               ",resync_offset_w_" + s + ",gates_" + s;
    }
    text_ += "\n";
  }
  void Add(std::uint64_t k, double t, const control::Abc& v_bus, double f_bus, bool closed,
           const std::vector<const CycleMeter*>& meters, const std::vector<const control::Telemetry*>& tel,
           const plant::NetworkInputs& cmd) {
    if (k % decimate_ != 0) return;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.6f,%.4f,%.4f,%.4f,%.4f,%d", t, v_bus[0], v_bus[1], v_bus[2], f_bus, closed ? 1 : 0);
    text_ += buf;
    for (std::size_t b = 0; b < meters.size(); ++b) {
      const CycleMeter& m = *meters[b];
      const control::Telemetry& te = *tel[b];
      std::snprintf(buf, sizeof buf, ",%.3f,%.3f,%.4f,%.4f,%d,%.3f,%d", m.p_w()[0] + m.p_w()[1] + m.p_w()[2],
                    m.q_var()[0] + m.q_var()[1] + m.q_var()[2],
                    std::max({m.i_rms_a()[0], m.i_rms_a()[1], m.i_rms_a()[2]}), te.freq_hz,
                    te.limiting[0] || te.limiting[1] || te.limiting[2] ? 1 : 0, te.resync_offset_w,
                    cmd.branch[b].gates_enabled ? 1 : 0);
      text_ += buf;
    }
    text_ += "\n";
  }
  const std::string& text() const { return text_; }

 private:
  std::uint64_t decimate_;
  std::string text_;
};

struct InverterSlot {
  control::ControllerParams cp;
  std::unique_ptr<control::Controller> ctrl;
  std::unique_ptr<SetpointPlayer> setpoints;
  std::uint64_t start_k = 0;
  control::ControllerInputs in;
  control::ControllerOutputs out;
};

std::vector<InverterSlot> MakeInverters(const Scenario& sc, const control::ControllerParams& cp,
                                        const RunOptions& opt) {
  std::vector<InverterSlot> v(sc.microgrid.inverters.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    const MicrogridInverter& inv = sc.microgrid.inverters[k];
    v[k].cp = ControllerForInverter(cp, inv);
    v[k].ctrl = control::MakeController(opt.controller, v[k].cp);
    v[k].setpoints = std::make_unique<SetpointPlayer>(sc);
    v[k].start_k = static_cast<std::uint64_t>(std::llround(inv.start_s / cp.ts_s));
    const auto init = v[k].ctrl->SetSetpoint(inv.initial ? *inv.initial : sc.initial);
    if (!init.ok()) {
      throw config::ConfigError(inv.where + ": inverter " + std::to_string(k + 1) + ": " + control::Describe(init));
    }
  }
  return v;
}

// One controller sample of inverter k (before its start: gates off, the controller not stepped).
void StepInverter(InverterSlot& s, std::uint64_t k, double t, const plant::NetworkMeasurements& m, int b,
                  bool resync, std::vector<std::string>* messages, plant::PlantInputs* cmd) {
  if (k < s.start_k) {
    *cmd = plant::PlantInputs{{0.0, 0.0, 0.0}, false};
    return;
  }
  s.setpoints->Apply(t, *s.ctrl, messages);
  const plant::PlantMeasurements& pm = m.branch[b];
  s.in.sample = k;
  s.in.t_s = t;
  s.in.v_pcc_v = pm.v_pcc_v;
  s.in.i_inv_a = pm.i_inv_a;
  s.in.v_grid_v = m.breaker_closed ? pm.v_grid_v : m.v_grid_side_v;
  s.in.v_dc_v = pm.v_dc_v;
  s.in.grid_breaker_closed = m.breaker_closed;
  s.ctrl->SetResync(resync);
  s.ctrl->Step(s.in, &s.out);
  *cmd = plant::PlantInputs{s.out.v_inv_ref_v, s.out.gates_enabled};
}

// Inverter b's row of its single-inverter CSV (RunOptions::inverter_csv): its branch with the grid
// voltage its controller is given (the grid side of the open breaker), as svoc-rt logs it.
void WriteInverterRow(TimeseriesWriter& w, double t, const plant::NetworkMeasurements& m, int b, const CycleMeter& cm,
                      const control::Telemetry& tel, const plant::PlantInputs& cmd) {
  const plant::PlantMeasurements& pm = m.branch[b];
  TimeseriesRow row{t, pm.v_pcc_v, pm.i_inv_a, m.breaker_closed ? pm.v_grid_v : m.v_grid_side_v, cm.p_w(), cm.q_var(),
                    cm.i_rms_a(), tel.setpoint_target.p_w, tel.freq_hz, {}, 0, 0, static_cast<int>(tel.estimator),
                    cmd.gates_enabled};
  for (int x = 0; x < 3; ++x) {
    row.v_ref_v[x] = tel.v_ref[x].real();
    row.limiting |= tel.limiting[x] << x;
    row.faulty |= tel.faulty[x] << x;
  }
  w.Write(row);
}

void Finish(const Scenario& sc, const plant::PlantConfig& pc, const RunOptions& opt, MicrogridScenarioPlant& plant,
            std::vector<InverterSlot>& inv, std::vector<MetricsAccumulator>& acc, const BusSeries& bus,
            MicrogridRunResult* res) {
  const double ts = pc.params.ts_s;
  for (std::size_t k = 0; k < inv.size(); ++k) {
    RunResult r;
    r.steps = res->steps;
    r.completed = res->completed;
    r.metrics = acc[k].Finish();
    r.rejected_setpoints = inv[k].ctrl->telemetry().rejected_setpoints;
    if (inv[k].ctrl->telemetry().trip.tripped()) r.trips.push_back(MakeTripRecord(inv[k].ctrl->telemetry().trip, ts));
    JudgeRun(acc[k], inv[k].cp, control::ControllerKindName(opt.controller), &r);
    if (opt.keep_trace) r.trace = {acc[k].t_s(), acc[k].p_w(), acc[k].q_var(), acc[k].i_rms_a()};
    for (const std::string& f : FailureLines(r)) res->failures.push_back("inverter " + std::to_string(k + 1) + ": " + f);
    res->ok = res->ok && r.ok;
    res->inverters.push_back(std::move(r));
  }
  std::vector<Window> ws = sc.windows;
  ws.insert(ws.begin(), Window{"run", kStartupS, sc.duration_s});
  for (const Window& w : ws) res->windows.push_back(BusWindow(w.name, w.t0_s, w.t1_s, bus, acc, res->rating_va));
  res->bus_verdicts = JudgeBus(sc, control::ControllerKindName(opt.controller),
                              BusJudge{bus, acc, res->rating_va, pc.params.grid_v_rms, ts});
  for (const Verdict& v : res->bus_verdicts) {
    if (v.judged && !v.ok) res->failures.push_back("bus: " + FailureLine(v));
  }
  res->ok = res->ok && RunOk(true, res->bus_verdicts);
  for (const BreakerRecord& b : plant.records()) {
    BreakerMetrics bm;
    bm.record = b;
    const std::size_t i0 = bus.Index(b.t_done_s), i1 = bus.Index(b.t_done_s + 1.0);
    for (std::size_t k = 0; k < acc.size(); ++k) {
      double pk = 0.0;
      for (std::size_t i = i0; i < i1 && i < acc[k].i_abs_a().size(); ++i)
        for (int x = 0; x < 3; ++x) pk = std::max(pk, acc[k].i_abs_a()[i][x]);
      bm.i_peak_after_a.push_back(pk);
    }
    if (!b.ok) {
      res->failures.push_back("breaker " + std::string(BreakerActionName(b.action)) + " at t = " + std::to_string(b.t_s) +
                              " s: " + b.outcome + ", expected " + (b.expect_closed ? "closed" : "refused") + " (" +
                              b.detail + ")");
      res->ok = false;
    }
    res->breaker.push_back(bm);
  }
  for (const LoadStepRecord& l : plant.load_records()) {
    res->load_steps.push_back(LoadStep(l, sc, bus, pc.params.grid_v_rms));
    if (!l.applied) res->messages.push_back("load step at t = " + std::to_string(l.t_s) + " s: " + l.detail);
  }
  res->ok = res->ok && res->completed;
}

}  // namespace

MicrogridRunResult RunMicrogrid(const Scenario& sc, const control::ControllerParams& cp,
                                const plant::PlantConfig& pc, const RunOptions& opt) {
  if (!sc.microgrid.present) throw config::ConfigError(sc.file + ": not a microgrid scenario (no [microgrid])");
  if (std::abs(pc.params.ts_s - cp.ts_s) > 1e-12) {
    throw config::ConfigError("plant.ts_s and controller.ts_s differ: lock-step needs one sample time");
  }
  MicrogridScenarioPlant plant(sc, pc, opt.solver, opt.preroll_s);
  std::vector<InverterSlot> inv = MakeInverters(sc, cp, opt);
  MicrogridRunResult res;
  std::vector<MetricsAccumulator> acc;
  acc.reserve(inv.size());
  for (std::size_t k = 0; k < inv.size(); ++k) {
    acc.emplace_back(sc, cp.ts_s, cp.f_n_hz, cp.v_n_rms);
    res.rating_va.push_back(inv[k].cp.s_rated_va);
  }
  BusSeries bus(cp.ts_s, cp.f_n_hz);
  GridReference grid_ref(sc, pc.params.grid_v_rms, pc.params.grid_hz);
  const std::uint64_t n = static_cast<std::uint64_t>(std::llround(sc.duration_s / cp.ts_s));
  plant::NetworkInputs cmd{};
  std::unique_ptr<MicrogridCsv> csv;
  std::vector<const CycleMeter*> meters;
  std::vector<const control::Telemetry*> tels;
  if (!opt.timeseries_csv.empty()) csv = std::make_unique<MicrogridCsv>(inv.size(), opt.csv_decimate);
  for (std::size_t b = 0; b < inv.size(); ++b) {
    meters.push_back(&acc[b].meter());
    tels.push_back(&inv[b].ctrl->telemetry());
  }
  res.limiting_samples.assign(inv.size(), 0);
  std::vector<std::unique_ptr<TimeseriesWriter>> inv_csv;
  for (std::size_t b = 0; b < inv.size() && b < opt.inverter_csv.size(); ++b)
    inv_csv.push_back(std::make_unique<TimeseriesWriter>(opt.inverter_csv[b]));
  const auto wall0 = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * cp.ts_s;
    if (opt.stop && opt.stop->load(std::memory_order_relaxed) != 0) {
      res.interrupted_by = opt.stop->load(std::memory_order_relaxed);
      res.completed = false;
      res.messages.push_back("interrupted by " + std::string(SignalName(res.interrupted_by)) + " at t=" +
                             std::to_string(t) + " s: the results cover the run up to there only");
      break;
    }
    const plant::NetworkMeasurements m = plant.Measure();
    const double f_grid = grid_ref.FrequencyHz(t);
    for (std::size_t b = 0; b < inv.size(); ++b) {
      StepInverter(inv[b], k, t, m, static_cast<int>(b), plant.resync_requested(), &res.messages, &cmd.branch[b]);
      const control::Telemetry& tel = inv[b].ctrl->telemetry();
      const double f = k < inv[b].start_k ? cp.f_n_hz : tel.freq_hz;
      acc[b].Add({t, m.branch[b].v_pcc_v, m.branch[b].i_inv_a, f, f_grid, tel.setpoint_target.p_w,
                  tel.setpoint_target.q_var});
    }
    bus.Add(t, m);
    for (std::size_t b = 0; b < inv.size(); ++b) {
      const auto& lim = inv[b].ctrl->telemetry().limiting;
      if (t >= kStartupS && (lim[0] || lim[1] || lim[2])) ++res.limiting_samples[b];
    }
    if (csv) csv->Add(k, t, bus.vrms_.back(), bus.f_.back(), m.breaker_closed, meters, tels, cmd);
    for (std::size_t b = 0; b < inv_csv.size(); ++b) {
      if (k % static_cast<std::uint64_t>(std::max(opt.csv_decimate, 1)) == 0) WriteInverterRow(*inv_csv[b], t, m, static_cast<int>(b), acc[b].meter(), *tels[b], cmd.branch[b]);
    }
    if (!StepPlantOrStop(plant, cmd, t, &res)) break;
  }
  RecordWallTime(wall0, cp.ts_s, &res);
  Finish(sc, pc, opt, plant, inv, acc, bus, &res);
  if (csv) out::WriteWholeFile(opt.timeseries_csv, csv->text());
  for (auto& w : inv_csv) w->Close();
  return res;
}

namespace {

nlohmann::json Abc(const control::Abc& v) { return {{"a", v[0]}, {"b", v[1]}, {"c", v[2]}}; }
nlohmann::json Opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
std::optional<double> NumOrNull(double v) { return std::isfinite(v) ? std::optional<double>(v) : std::nullopt; }

nlohmann::json BusJson(const MicrogridRunResult& r) {
  using nlohmann::json;
  json ws = json::array();
  for (const BusWindowMetrics& w : r.windows) {
    ws.push_back({{"name", w.name}, {"t0_s", w.t0_s}, {"t1_s", w.t1_s}, {"v_rms_min_v", Abc(w.v_rms_min_v)},
                  {"v_rms_max_v", Abc(w.v_rms_max_v)}, {"v_rms_mean_v", Abc(w.v_rms_mean_v)},
                  {"f_min_hz", w.f_min_hz}, {"f_max_hz", w.f_max_hz}, {"f_mean_hz", w.f_mean_hz},
                  {"breaker_closed_start", w.breaker_closed_start}, {"breaker_closed_end", w.breaker_closed_end},
                  {"breaker_closed_fraction", w.breaker_closed_fraction}, {"p_w", w.p_w}, {"q_var", w.q_var},
                  {"p_share", w.p_share}, {"q_share", w.q_share}, {"rating_share", w.rating_share},
                  {"p_share_err_pct", w.p_share_err_pct}, {"q_share_err_pct", w.q_share_err_pct}});
  }
  json br = json::array();
  for (const BreakerMetrics& b : r.breaker) {
    const BreakerRecord& x = b.record;
    br.push_back({{"t_s", x.t_s}, {"action", BreakerActionName(x.action)}, {"outcome", x.outcome},
                  {"t_done_s", x.t_done_s}, {"detail", x.detail}, {"sync_valid", x.sync.valid},
                  {"df_hz", x.sync.df_hz}, {"dphi_deg", x.sync.dphi_deg}, {"dv_pct", x.sync.dv_pct},
                  {"ok", x.ok}, {"i_peak_after_a", b.i_peak_after_a}});
  }
  json ls = json::array();
  for (const LoadStepMetrics& l : r.load_steps) {
    ls.push_back({{"t_s", l.record.t_s}, {"bank", l.record.bank + 1}, {"applied", l.record.applied},
                  {"detail", l.record.detail}, {"v_recovery_s", Opt(l.v_recovery_s)}, {"v_min_pu", l.v_min_pu},
                  {"v_max_pu", l.v_max_pu}});
  }
  json vs = json::array();
  for (const Verdict& v : r.bus_verdicts) {
    vs.push_back({{"criterion", v.criterion}, {"label", v.label}, {"check", v.check}, {"window", v.window},
                  {"t0_s", v.t0_s}, {"t1_s", v.t1_s}, {"phase", v.phase}, {"value", Opt(NumOrNull(v.value))},
                  {"op", v.op}, {"limit", Opt(NumOrNull(v.limit))}, {"unit", v.unit}, {"ok", v.ok},
                  {"judged", v.judged}, {"n", v.n}, {"t_worst_s", Opt(NumOrNull(v.t_worst_s))}, {"detail", v.detail}});
  }
  return {{"windows", ws}, {"breaker", br}, {"load_steps", ls}, {"verdicts", vs}};
}

}  // namespace

std::string MicrogridMetricsJson(const Scenario& sc, const RunOptions& opt, const MicrogridRunResult& r) {
  using nlohmann::json;
  // The run's header (scenario, file, controller, solver, duration, steps, timing, ok, completed,
  // interrupted, messages) as the single-inverter document writes it; its per-run sections belong to
  // the inverters here.
  RunResult head;
  head.steps = r.steps;
  head.wall_s = r.wall_s;
  head.realtime_factor = r.realtime_factor;
  head.ok = r.ok;
  head.completed = r.completed;
  head.interrupted_by = r.interrupted_by;
  head.messages = r.messages;
  json j = json::parse(MetricsJson(sc, opt, head));
  for (const char* k : {"trips", "verdicts", "windows", "events", "overall", "rejected_setpoints"}) j.erase(k);
  j["failures"] = r.failures;
  j["bus"] = BusJson(r);
  j["limiting_samples"] = r.limiting_samples;
  json inv = json::array();
  for (std::size_t k = 0; k < r.inverters.size(); ++k) {
    // Each inverter's record is the single-inverter metrics.json document (README "Metrics").
    json one = json::parse(MetricsJson(sc, opt, r.inverters[k]));
    one["inverter"] = k + 1;
    one["rating_va"] = r.rating_va[k];
    inv.push_back(one);
  }
  j["inverters"] = inv;
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

void WriteMicrogridMetricsJson(const std::string& path, const Scenario& sc, const RunOptions& opt,
                               const MicrogridRunResult& r) {
  out::WriteWholeFile(path, MicrogridMetricsJson(sc, opt, r));
}

}  // namespace svoc::sim
