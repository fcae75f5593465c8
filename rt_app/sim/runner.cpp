#include "sim/runner.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "config/config_reader.hpp"
#include "sim/output_set.hpp"
#include "sim/scenario_player.hpp"
#include "sim/stop_signal.hpp"
#include "sim/timeseries.hpp"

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
  auto ctrl = control::MakeController(opt.controller, cp);
  const auto init = ctrl->SetSetpoint(sc.initial);
  if (!init.ok()) throw config::ConfigError(sc.file + ": [initial]: " + control::Describe(init));

  std::unique_ptr<TimeseriesWriter> csv;
  if (!opt.timeseries_csv.empty()) csv = std::make_unique<TimeseriesWriter>(opt.timeseries_csv);

  MetricsAccumulator acc(sc, pp.ts_s, cp.f_n_hz);
  control::ControllerInputs in;
  control::ControllerOutputs out;
  const std::uint64_t n = static_cast<std::uint64_t>(std::llround(sc.duration_s / pp.ts_s));
  const auto wall0 = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * pp.ts_s;
    if (opt.stop && opt.stop->load(std::memory_order_relaxed) != 0) {
      res.interrupted_by = opt.stop->load(std::memory_order_relaxed);
      res.ok = false;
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
    ctrl->Step(in, &out);
    const control::Telemetry& tel = ctrl->telemetry();
    acc.Add(t, m.v_pcc_v, m.i_inv_a, tel.freq_hz, tel.setpoint_target.p_w);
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
    const plant::StepStatus st = plant.Step({out.v_inv_ref_v, out.gates_enabled});
    if (st != plant::StepStatus::kOk) {
      res.ok = false;
      res.messages.push_back("t=" + std::to_string(t) + " s: plant step failed: " + plant::ToString(st));
      break;
    }
    ++res.steps;
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.realtime_factor = res.wall_s > 0 ? static_cast<double>(res.steps) * pp.ts_s / res.wall_s : 0.0;
  if (csv) csv->Close();
  res.rejected_setpoints = ctrl->telemetry().rejected_setpoints;
  res.metrics = acc.Finish();
  if (opt.keep_trace) res.trace = {acc.t_s(), acc.p_w(), acc.q_var(), acc.i_rms_a()};
  return res;
}

void WriteMetricsJson(const std::string& path, const Scenario& sc, const RunOptions& opt,
                      const RunResult& r) {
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
  j["interrupted"] = r.interrupted_by ? json(SignalName(r.interrupted_by)) : json(nullptr);
  j["messages"] = r.messages;
  j["rejected_setpoints"] = r.rejected_setpoints;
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
    es.push_back({{"t_s", e.t_s}, {"kind", e.kind}, {"label", e.label}, {"p_ref_w", abc(e.p_ref_w)},
                  {"recovery_s", rec}});
  }
  j["events"] = es;
  j["overall"] = {{"i_rms_max_a", abc(r.metrics.i_rms_max_a)},
                  {"i_inst_max_a", r.metrics.i_inst_max_a},
                  {"f_min_hz", r.metrics.f_min_hz},
                  {"f_max_hz", r.metrics.f_max_hz}};
  // Invalid UTF-8 (a message quoting a file name) is replaced, never an exception after the run.
  out::WriteWholeFile(path, j.dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

}  // namespace svoc::sim
