#include "rt_app/sim/runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "plant_hil/playback/scenario_plant.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/output/output_set.hpp"
#include "rt_app/output/stop_signal.hpp"
#include "rt_app/sim/run_loop.hpp"
#include "rt_app/sim/setpoint_player.hpp"
#include "rt_app/sim/timeseries.hpp"

namespace svoc::sim {
RunResult RunScenario(const Scenario& sc, const control::ControllerParams& cp,
                      const plant::PlantParams& pp_in, const RunOptions& opt) {
  const plant::PlantParams& pp = pp_in;
  if (std::abs(pp.ts_s - cp.ts_s) > 1e-12) {
    throw config::ConfigError("plant.ts_s and controller.ts_s differ: lock-step needs one sample time");
  }
  ScenarioPlant plant(sc, pp, opt.solver, opt.preroll_s);
  SetpointPlayer setpoints(sc);

  RunResult res;
  std::unique_ptr<SplitBench> bench;
  std::unique_ptr<control::Controller> own;
  if (opt.split) {
    try {
      bench = std::make_unique<SplitBench>(opt.controller, cp, *opt.split);
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError(e.what());
    }
  } else {
    own = control::MakeController(opt.controller, cp);
  }
  control::Controller* ctrl = bench ? &bench->controller() : own.get();
  const auto init = ctrl->SetSetpoint(sc.initial);
  if (!init.ok()) throw config::ConfigError(sc.file + ": [initial]: " + control::Describe(init));

  std::unique_ptr<TimeseriesWriter> csv;
  if (!opt.timeseries_csv.empty()) csv = std::make_unique<TimeseriesWriter>(opt.timeseries_csv);

  MetricsAccumulator acc(sc, pp.ts_s, cp.f_n_hz, cp.v_n_rms);
  GridReference grid_ref(sc, pp.grid_v_rms, pp.grid_hz);
  control::ControllerInputs in;
  control::ControllerOutputs out;
  const std::uint64_t n = static_cast<std::uint64_t>(std::llround(sc.duration_s / pp.ts_s));
  const auto wall0 = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * pp.ts_s;
    if (opt.stop && opt.stop->load(std::memory_order_relaxed) != 0) {
      res.interrupted_by = opt.stop->load(std::memory_order_relaxed);
      res.completed = false;
      res.messages.push_back("interrupted by " + std::string(SignalName(res.interrupted_by)) + " at t=" +
                             std::to_string(t) + " s (sample " + std::to_string(k) + " of " + std::to_string(n) +
                             "): the results cover the run up to there only");
      break;
    }
    setpoints.Apply(t, *ctrl, &res.messages);
    const plant::PlantMeasurements m = plant.Measure();
    in.sample = k;
    in.t_s = t;
    in.v_pcc_v = m.v_pcc_v;
    in.i_inv_a = m.i_inv_a;
    in.v_grid_v = m.v_grid_v;
    in.v_dc_v = m.v_dc_v;
    plant::PlantInputs pin;
    if (bench) {
      pin = bench->Step(k, m);
      out.v_inv_ref_v = pin.u_inv_v;
      out.gates_enabled = pin.gates_enabled;
    } else {
      ctrl->Step(in, &out);
      pin = plant::PlantInputs{out.v_inv_ref_v, out.gates_enabled};
    }
    const control::Telemetry& tel = ctrl->telemetry();
    acc.Add({t, m.v_pcc_v, m.i_inv_a, tel.freq_hz, grid_ref.FrequencyHz(t), tel.setpoint_target.p_w,
             tel.setpoint_target.q_var});
    if (csv && k % static_cast<std::uint64_t>(opt.csv_decimate) == 0) {
      const auto& cm = acc.meter();
      TimeseriesRow row{t, m.v_pcc_v, m.i_inv_a, m.v_grid_v, cm.p_w(), cm.q_var(), cm.i_rms_a(),
                        tel.setpoint_target.p_w, tel.freq_hz, {}, 0, 0,
                        static_cast<int>(tel.estimator), out.gates_enabled};
      for (int x = 0; x < 3; ++x) {
        row.v_ref_v[x] = tel.v_ref[x].real();
        row.limiting |= tel.limiting[x] << x;
        row.faulty |= tel.faulty[x] << x;
      }
      csv->Write(row);
    }
    if (!StepPlantOrStop(plant, pin, t, &res)) break;
  }
  RecordWallTime(wall0, pp.ts_s, &res);
  if (csv) csv->Close();
  res.rejected_setpoints = ctrl->telemetry().rejected_setpoints;
  res.metrics = acc.Finish();
  if (ctrl->telemetry().trip.tripped())
    res.trips.push_back(MakeTripRecord(ctrl->telemetry().trip, bench ? bench->exchange_period_s() : pp.ts_s));
  if (bench) res.split = bench->stats();
  JudgeRun(acc, cp, control::ControllerKindName(opt.controller), &res);
  if (opt.keep_trace) res.trace = {acc.t_s(), acc.p_w(), acc.q_var(), acc.i_rms_a()};
  return res;
}

std::vector<std::string> FailureLines(const RunResult& r) {
  std::vector<std::string> out;
  for (const TripRecord& t : r.trips) out.push_back("TRIP at t = " + std::to_string(t.t_s) + " s: " + t.detail);
  for (const Verdict& v : r.verdicts)
    if (v.judged && !v.ok) out.push_back(FailureLine(v));
  return out;
}

void JudgeRun(const MetricsAccumulator& acc, const control::ControllerParams& cp, const std::string& controller,
              RunResult* r) {
  JudgeContext ctx{controller, cp.loop.i_max_rms_a, cp.s_rated_va, r->trips};
  r->verdicts = Judge(acc, ctx);
  r->ok = RunOk(r->completed, r->verdicts);
}

namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json VerdictsJson(const std::vector<Verdict>& vs) {
  nlohmann::json a = nlohmann::json::array();
  for (const Verdict& v : vs) {
    a.push_back({{"criterion", v.criterion}, {"label", v.label}, {"check", v.check}, {"window", v.window},
                 {"t0_s", v.t0_s}, {"t1_s", v.t1_s}, {"phase", v.phase}, {"value", Num(v.value)},
                 {"op", v.op}, {"limit", Num(v.limit)}, {"unit", v.unit}, {"ok", v.ok}, {"judged", v.judged},
                 {"n", v.n}, {"t_worst_s", Num(v.t_worst_s)}, {"detail", v.detail}});
  }
  return a;
}

nlohmann::json TripsJson(const std::vector<TripRecord>& ts) {
  nlohmann::json a = nlohmann::json::array();
  for (const TripRecord& t : ts) {
    a.push_back({{"cause", t.cause}, {"phase", t.phase >= 0 ? nlohmann::json(std::string(1, char('a' + t.phase))) : nlohmann::json(nullptr)},
                 {"t_s", t.t_s}, {"sample", t.sample}, {"value", t.value}, {"limit", t.limit},
                 {"detail", t.detail}});
  }
  return a;
}

nlohmann::json OptNum(const std::optional<double>& v) { return v ? Num(*v) : nlohmann::json(nullptr); }

nlohmann::json SequenceJson(const SequenceMetrics& s) {
  return {{"t0_s", s.t0_s},           {"t1_s", s.t1_s},
          {"v_pos_pu", s.v_pos_pu},   {"v_neg_pu", s.v_neg_pu},
          {"v_pos_pre_pu", s.v_pos_pre_pu}, {"i_pos_a", s.i_pos_a},
          {"i_neg_a", s.i_neg_a},     {"iq_pos_a", s.iq_pos_a},
          {"id_pos_a", s.id_pos_a},   {"iq_pos_pre_a", s.iq_pos_pre_a},
          {"i_neg_pre_a", s.i_neg_pre_a}, {"i_neg_angle_deg", OptNum(s.i_neg_angle_deg)},
          {"iq_response_s", OptNum(s.iq_response_s)}, {"i_neg_response_s", OptNum(s.i_neg_response_s)}};
}

}  // namespace

void WriteMetricsJson(const std::string& path, const Scenario& sc, const RunOptions& opt,
                      const RunResult& r) {
  out::WriteWholeFile(path, MetricsJson(sc, opt, r));
}

std::string MetricsJson(const Scenario& sc, const RunOptions& opt, const RunResult& r) {
  using nlohmann::json;
  auto abc = [](const control::Abc& v) { return json{{"a", v[0]}, {"b", v[1]}, {"c", v[2]}}; };
  json j;
  j["scenario"] = sc.name;
  j["file"] = out::Printable(sc.file);
  j["controller"] = control::ControllerKindName(opt.controller);
  j["solver"] = !opt.label.empty() ? opt.label : (opt.solver == plant::PlantSolverKind::kArkode ? "arkode" : "exact");
  j["duration_s"] = sc.duration_s;
  j["steps"] = r.steps;
  j["wall_s"] = r.wall_s;
  j["realtime_factor"] = r.realtime_factor;
  j["ok"] = r.ok;
  j["completed"] = r.completed;
  j["interrupted"] = r.interrupted_by ? json(SignalName(r.interrupted_by)) : json(nullptr);
  j["trips"] = TripsJson(r.trips);
  j["verdicts"] = VerdictsJson(r.verdicts);
  j["messages"] = r.messages;
  j["rejected_setpoints"] = r.rejected_setpoints;
  if (r.split) {
    const SplitStats& s = *r.split;
    j["link"] = {{"mode", "split"}, {"link", s.link}, {"regulator", s.mode}, {"exchange_hz", s.rate_hz}, {"divider", s.divider},
                 {"delay_samples", s.delay_samples}, {"latency_s", s.latency_s}, {"bus_load", s.load},
                 {"exchanges", s.exchanges}, {"lost_board_to_host", s.lost_up}, {"lost_host_to_board", s.lost_down},
                 {"stale_samples", s.stale_samples}, {"board_trips", s.board_trips}};
  }
  json ws = json::array();
  for (const auto& w : r.metrics.windows) {
    ws.push_back({{"name", w.name}, {"t0_s", w.t0_s}, {"t1_s", w.t1_s}, {"p_mean_w", abc(w.p_mean_w)},
                  {"q_mean_var", abc(w.q_mean_var)}, {"i_rms_max_a", abc(w.i_rms_max_a)},
                  {"i_peak_max_a", abc(w.i_peak_max_a)},
                  {"f_min_hz", w.f_min_hz}, {"f_max_hz", w.f_max_hz}});
  }
  j["windows"] = ws;
  json es = json::array();
  for (const auto& e : r.metrics.events) {
    json rec;
    for (int x = 0; x < 3; ++x) {
      const char* k = x == 0 ? "a" : (x == 1 ? "b" : "c");
      rec[k] = e.recovery_s[x] ? json(*e.recovery_s[x]) : json(nullptr);
    }
    json ev = {{"t_s", e.t_s}, {"kind", e.kind}, {"label", e.label}, {"p_ref_w", abc(e.p_ref_w)},
               {"recovery_s", rec}};
    if (e.sequence) ev["sequence"] = SequenceJson(*e.sequence);
    es.push_back(ev);
  }
  j["events"] = es;
  j["overall"] = {{"i_rms_max_a", abc(r.metrics.i_rms_max_a)},
                  {"i_inst_max_a", r.metrics.i_inst_max_a},
                  {"f_min_hz", r.metrics.f_min_hz},
                  {"f_max_hz", r.metrics.f_max_hz}};
  // Invalid UTF-8 (a message quoting a file name) is replaced, never an exception after the run.
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

}  // namespace svoc::sim
