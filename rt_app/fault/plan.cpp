#include "rt_app/fault/plan.hpp"

#include <cstdio>

#include "rt_app/fault/errors.hpp"

namespace svoc::fault {

std::string DescribeEvent(const sim::GridEvent& e) {
  char buf[256];
  std::string s;
  std::snprintf(buf, sizeof buf, "+%.3f s  %-3s", e.t_s, sim::PhasesName(e.phases).c_str());
  s = buf;
  if (e.clear) s += "  clear (nominal amplitude and frequency)";
  if (e.residual_pu) {
    std::snprintf(buf, sizeof buf, "  residual %.3f pu", *e.residual_pu);
    s += buf;
  }
  if (e.phase_jump_deg) {
    std::snprintf(buf, sizeof buf, "  jump %+.1f deg", *e.phase_jump_deg);
    s += buf;
  }
  if (e.frequency_hz) {
    std::snprintf(buf, sizeof buf, "  f %.3f Hz", *e.frequency_hz);
    s += buf;
  }
  if (e.ramp_s > 0) {
    std::snprintf(buf, sizeof buf, "  ramp %.3f s", e.ramp_s);
    s += buf;
  }
  return s;
}

std::string DescribeSetpoint(const PowerSetpoint& sp) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "P* = [%.1f, %.1f, %.1f] W  Q* = [%.1f, %.1f, %.1f] var", sp.p_w[0], sp.p_w[1],
                sp.p_w[2], sp.q_var[0], sp.q_var[1], sp.q_var[2]);
  return buf;
}

Plan MakeSagPlan(const SagArgs& a) {
  if (!a.residual_pu && !a.jump_deg && !a.frequency_hz) {
    throw InputError("sag: the event changes nothing (give a RESIDUAL such as 0.1pu / 5V / 10%, --jump or --freq)");
  }
  if (a.for_s) {
    if (*a.for_s <= 0.0) throw InputError("argument --for: must be > 0 (a duration, e.g. 500ms)");
    if (*a.for_s <= a.ramp_s) {
      throw InputError("argument --for: must be longer than --ramp (the ramp is part of the event's duration)");
    }
  }
  Plan p;
  p.start_delay_s = a.at_s;
  p.name = "sag " + sim::PhasesName(a.phases);
  sim::GridEvent e;
  e.t_s = 0.0;
  e.phases = a.phases;
  e.residual_pu = a.residual_pu;
  e.phase_jump_deg = a.jump_deg;
  e.frequency_hz = a.frequency_hz;
  e.ramp_s = a.ramp_s;
  e.label = p.name;
  p.grid.push_back(e);
  if (a.for_s) {
    sim::GridEvent c;
    c.t_s = *a.for_s;
    c.phases = a.phases;
    c.clear = true;
    c.ramp_s = a.ramp_s;
    c.label = "clear " + sim::PhasesName(a.phases);
    p.grid.push_back(c);
    p.end_s = *a.for_s;
  }
  return p;
}

Plan MakeClearPlan(const std::array<bool, 3>& phases, double ramp_s, double at_s) {
  Plan p;
  p.name = "clear " + sim::PhasesName(phases);
  p.start_delay_s = at_s;
  sim::GridEvent c;
  c.phases = phases;
  c.clear = true;
  c.ramp_s = ramp_s;
  c.label = p.name;
  p.grid.push_back(c);
  return p;
}

Plan MakeSetpointPlan(const PowerSetpoint& sp, double at_s) {
  Plan p;
  p.name = "setpoint";
  p.start_delay_s = at_s;
  p.initial = sp;
  return p;
}

Plan PlanFromScenario(const sim::Scenario& sc, double at_s) {
  Plan p;
  p.name = sc.name;
  p.start_delay_s = at_s;
  p.end_s = sc.duration_s;
  p.grid = sc.grid;
  // The end of a scenario restores nominal: phases still away from nominal get a clear at
  // duration_s, so that a scenario played on a real source always ends by itself.
  std::array<bool, 3> off{false, false, false};
  for (const sim::GridEvent& e : p.grid)
    for (int x = 0; x < 3; ++x)
      if (e.phases[x]) off[x] = !e.clear;
  if (off[0] || off[1] || off[2]) {
    sim::GridEvent c;
    c.t_s = sc.duration_s;
    c.phases = off;
    c.clear = true;
    c.label = "end of scenario: clear " + sim::PhasesName(off);
    p.grid.push_back(c);
  }
  p.initial = sc.initial;
  p.setpoints = sc.setpoints;
  return p;
}

}  // namespace svoc::fault
