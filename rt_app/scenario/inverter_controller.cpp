#include "rt_app/scenario/inverter_controller.hpp"

#include "rt_app/control/oscillator.hpp"

namespace svoc::sim {

control::ControllerParams ControllerForRating(const control::ControllerParams& cp, double rating_va) {
  control::ControllerParams p = cp;
  const double r = rating_va / cp.s_rated_va;
  p.s_rated_va = rating_va;
  p.osc = control::OscillatorFromDroops(cp.osc.sync_droop_pct, cp.osc.q_v_droop_pct, cp.osc.k_v, cp.osc.k_i,
                                        cp.v_n_rms, cp.f_n_hz, rating_va / 3.0);
  p.osc.sync_droop_pct = cp.osc.sync_droop_pct;
  p.osc.q_v_droop_pct = cp.osc.q_v_droop_pct;
  p.loop.i_max_rms_a = cp.loop.i_max_rms_a * r;
  p.protection.oc_trip_a = cp.protection.oc_trip_a * r;
  p.ramp_w_per_s = cp.ramp_w_per_s * r;
  p.island.virtual_l_h = cp.island.virtual_l_h / r;  // the same virtual reactance in per unit of its rating
  return p;
}

control::ControllerParams ControllerForInverter(const control::ControllerParams& cp, const MicrogridInverter& inv) {
  control::ControllerParams p = ControllerForRating(cp, inv.rating_va);
  if (inv.ldc_r_ohm) p.island.ldc_r_ohm = *inv.ldc_r_ohm;
  if (inv.ldc_l_h) p.island.ldc_l_h = *inv.ldc_l_h;
  return p;
}

}  // namespace svoc::sim
