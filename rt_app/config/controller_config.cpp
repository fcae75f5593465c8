#include "rt_app/config/controller_config.hpp"

#include "rt_app/control/oscillator.hpp"

#include <cmath>

namespace svoc::config {
namespace {
constexpr double kSqrt2Local = 1.4142135623730951;
}

control::ControllerParams LoadControllerParams(TableReader& t) {
  control::ControllerParams p;
  p.v_n_rms = t.Number("v_n_rms", 1.0, 1000.0, "V rms");
  p.f_n_hz = t.Number("f_n_hz", 40.0, 70.0, "Hz");
  p.ts_s = t.Number("ts_s", 1e-6, 1e-3, "s");
  p.s_rated_va = t.Number("s_rated_va", 1.0, 1e6, "VA");
  p.ramp_w_per_s = t.Number("ramp_w_per_s", 1.0, 1e7, "W/s");
  p.sync_s = t.Number("sync_s", 0.0, 10.0, "s");

  TableReader o = t.Table("oscillator");
  const double k_v = o.Number("k_v", 1e-3, 1e3, "V/V");
  const double k_i = o.Number("k_i", 1e-3, 1e3, "A/A");
  const double sync_droop = o.Number("sync_droop_pct", 0.01, 20.0, "%");
  const double q_v_droop = o.Number("q_v_droop_pct", 0.1, 50.0, "%");
  o.Finish();
  p.osc = control::OscillatorFromDroops(sync_droop, q_v_droop, k_v, k_i, p.v_n_rms, p.f_n_hz, p.s_rated_va / 3.0);
  p.osc.sync_droop_pct = sync_droop;
  p.osc.q_v_droop_pct = q_v_droop;

  TableReader q = t.Table("qsg");
  p.qsg.k = q.Number("k", 0.1, 5.0, "1");
  p.qsg.k_dc = q.Number("k_dc", 0.01, 5.0, "1");
  p.qsg.retune_hz = q.Number("retune_hz", 1e-4, 1.0, "Hz");
  q.Finish();

  TableReader l = t.Table("loop");
  p.loop.kp_v = l.Number("kp_v", 0.0, 10.0, "A/V");
  p.loop.ki_v = l.Number("ki_v", 0.0, 1e5, "A/(V s)");
  p.loop.ki_v_rotation_deg = l.Number("ki_v_rotation_deg", -90.0, 90.0, "deg");
  p.loop.k_aw = l.Number("k_aw", 0.0, 1e5, "1/s");
  p.loop.c_ff_f = l.Number("c_ff_f", 0.0, 1e-3, "F");
  p.loop.kp_i = l.Number("kp_i", 0.1, 100.0, "V/A");
  p.loop.i_max_rms_a = l.Number("i_max_rms_a", 0.1, 1000.0, "A rms");
  l.Finish();

  TableReader f = t.Table("fault");
  p.fault.detect_pu = f.Number("detect_pu", 0.01, 0.95, "pu");
  p.fault.release_pu = f.Number("release_pu", 0.02, 1.0, "pu");
  p.fault.detect_s = f.Number("detect_s", 0.0, 1.0, "s");
  p.fault.release_s = f.Number("release_s", 0.0, 10.0, "s");
  p.fault.dev_on_pu = f.Number("dev_on_pu", 0.01, 10.0, "pu");
  p.fault.dev_off_pu = f.Number("dev_off_pu", 0.0, 10.0, "pu");
  p.fault.dev_ratio = f.Number("dev_ratio", 1.0, 100.0, "1");
  if (p.fault.dev_off_pu >= p.fault.dev_on_pu) {
    f.Fail("dev_off_pu", "must be below dev_on_pu = " + std::to_string(p.fault.dev_on_pu) +
                             " (hysteresis), got " + std::to_string(p.fault.dev_off_pu));
  }
  if (p.fault.release_pu <= p.fault.detect_pu) {
    f.Fail("release_pu", "must be greater than detect_pu = " + std::to_string(p.fault.detect_pu) +
                             " (hysteresis), got " + std::to_string(p.fault.release_pu));
  }
  f.Finish();

  TableReader fq = t.Table("frequency");
  p.freq.droop_pct = fq.Number("droop_pct", 0.1, 20.0, "%");
  p.freq.tau_c_s = fq.Number("tau_c_s", 1e-3, 10.0, "s");
  p.freq.p_limit_pu = fq.Number("p_limit_pu", 0.1, 10.0, "pu");
  p.freq.x_grid_ohm = fq.Number("x_grid_ohm", 0.0, 100.0, "ohm");
  p.freq.v_min_pu = fq.Number("v_min_pu", 0.0, 1.0, "pu");
  fq.Finish();

  TableReader qt = t.Table("q_tracking");
  p.qtrack.k_q = qt.Number("k_q", 0.0, 100.0, "1/s");
  p.qtrack.band_pu = qt.Number("band_pu", 0.0, 0.5, "pu");
  p.qtrack.trim_max_pu = qt.Number("trim_max_pu", 0.0, 0.5, "pu");
  p.qtrack.limit_hold_s = qt.Number("limit_hold_s", 0.0, 1.0, "s");
  qt.Finish();

  // Islanded operation (rt_app/control/island.hpp); optional: a table without it gets these defaults.
  if (t.Has("island")) {
    TableReader is = t.Table("island");
    p.island.resync_tau_s = is.NumberOr("resync_tau_s", p.island.resync_tau_s, 0.01, 100.0, "s");
    p.island.resync_k_phase = is.NumberOr("resync_k_phase", p.island.resync_k_phase, 0.0, 100.0, "1/s");
    p.island.resync_max_pu = is.NumberOr("resync_max_pu", p.island.resync_max_pu, 0.0, 1.0, "pu");
    p.island.ki_v = is.NumberOr("ki_v", p.island.ki_v, 0.0, 1e5, "A/(V s)");
    p.island.ki_v_rotation_deg = is.NumberOr("ki_v_rotation_deg", p.island.ki_v_rotation_deg, -90.0, 90.0, "deg");
    p.island.sync_feedback = is.BoolOr("sync_feedback", p.island.sync_feedback);
    p.island.q_trim_fade_s = is.NumberOr("q_trim_fade_s", p.island.q_trim_fade_s, 0.0, 100.0, "s");
    p.island.virtual_l_h = is.NumberOr("virtual_l_h", p.island.virtual_l_h, 0.0, 0.1, "H");
    is.Finish();
  }

  TableReader pr = t.Table("protection");
  p.protection.oc_trip_a = pr.Number("oc_trip_a", 0.1, 1000.0, "A");
  p.protection.vdc_min_v = pr.Number("vdc_min_v", 0.0, 2000.0, "V");
  p.protection.vdc_max_v = pr.Number("vdc_max_v", 1.0, 2000.0, "V");
  p.protection.v_pcc_max_pu = pr.Number("v_pcc_max_pu", 1.0, 3.0, "pu");
  p.protection.v_pcc_max_s = pr.Number("v_pcc_max_s", 0.0, 10.0, "s");
  p.protection.f_min_hz = pr.Number("f_min_hz", 0.5 * p.f_n_hz, p.f_n_hz, "Hz");
  p.protection.f_max_hz = pr.Number("f_max_hz", p.f_n_hz, 1.5 * p.f_n_hz, "Hz");
  p.protection.f_range_s = pr.Number("f_range_s", 0.0, 3600.0, "s");
  p.protection.slip_cycles = pr.Number("slip_cycles", 0.25, 100.0, "turns");
  p.protection.slip_leak_s = pr.Number("slip_leak_s", 0.01, 3600.0, "s");
  p.protection.max_bad_samples = static_cast<int>(pr.Integer("max_bad_samples", 1, 1000));
  if (p.protection.vdc_max_v <= p.protection.vdc_min_v) {
    pr.Fail("vdc_max_v", "must be greater than vdc_min_v = " + std::to_string(p.protection.vdc_min_v));
  }
  if (p.protection.oc_trip_a <= kSqrt2Local * p.loop.i_max_rms_a) {
    pr.Fail("oc_trip_a", "must be above the limiter's peak sqrt(2)*i_max_rms_a = " +
                             std::to_string(kSqrt2Local * p.loop.i_max_rms_a) + " A");
  }
  pr.Finish();

  // Cross-checks that single keys cannot express.
  if (p.loop.k_aw * p.ts_s >= 1.0) {
    l.Fail("k_aw", "k_aw * ts_s must be < 1 for a stable discrete anti-windup (k_aw <= " +
                       std::to_string(1.0 / p.ts_s) + " 1/s)");
  }
  t.Finish();
  return p;
}

control::ControllerParams LoadControllerParamsFromFile(const std::string& path) {
  const toml::table root = ParseFile(path);
  TableReader r(root, path);
  TableReader c = r.Table("controller");
  return LoadControllerParams(c);
}

}  // namespace svoc::config
