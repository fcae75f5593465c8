// Pure codec between the front-end structs (io_drivers/frontend.hpp) and the LCM message types
// (lcm_types/). No sockets; testable alone. The generated types hold fixed-size arrays only, so
// these conversions (and encode/decode) do not allocate.
// Real-time safety: all functions noexcept and allocation-free (but the RT thread never calls
// them: the LCM thread does).
#pragma once

#include <cstdint>
#include <ctime>

#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/measurement_t.hpp>

#include "io_drivers/frontend.hpp"

namespace svoc::io {

static_assert(plant_status::kGridBreakerOpen == static_cast<std::uint32_t>(svoc_lcm::measurement_t::STATUS_GRID_BREAKER_OPEN));
static_assert(plant_status::kResyncRequest == static_cast<std::uint32_t>(svoc_lcm::measurement_t::STATUS_RESYNC_REQUEST));

// CLOCK_REALTIME in us since the epoch (LCM's utime convention).
inline std::int64_t UtimeNow() noexcept {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

inline void ToLcm(const Measurement& m, std::int64_t seq, svoc_lcm::measurement_t* o) noexcept {
  o->utime = UtimeNow();
  o->seq = seq;
  o->sample = static_cast<std::int64_t>(m.sample);
  o->t_s = m.t_s;
  for (int x = 0; x < 3; ++x) {
    o->i_inv_a[x] = m.i_inv_a[x];
    o->v_pcc_v[x] = m.v_pcc_v[x];
    o->v_grid_v[x] = m.v_grid_v[x];
  }
  o->v_dc_v = m.v_dc_v;
  o->board_status = static_cast<std::int32_t>(m.board_status);
}

// False if the message is not a measurement we can use (negative sample counter).
inline bool FromLcm(const svoc_lcm::measurement_t& i, Measurement* m) noexcept {
  if (i.sample < 0) return false;
  m->sample = static_cast<std::uint64_t>(i.sample);
  m->t_s = i.t_s;
  for (int x = 0; x < 3; ++x) {
    m->i_inv_a[x] = i.i_inv_a[x];
    m->v_pcc_v[x] = i.v_pcc_v[x];
    m->v_grid_v[x] = i.v_grid_v[x];
  }
  m->v_dc_v = i.v_dc_v;
  m->board_status = static_cast<std::uint32_t>(i.board_status);
  return true;
}

inline void ToLcm(const Command& c, double t_s, std::int64_t seq, svoc_lcm::command_t* o) noexcept {
  o->utime = UtimeNow();
  o->seq = seq;
  o->sample = static_cast<std::int64_t>(c.sample);
  o->t_s = t_s;
  for (int x = 0; x < 3; ++x) {
    o->v_inv_ref_v[x] = c.v_inv_ref_v[x];
    o->modulation[x] = c.modulation[x];
  }
  o->gates_enabled = c.gates_enabled;
}

inline bool FromLcm(const svoc_lcm::command_t& i, Command* c) noexcept {
  if (i.sample < 0) return false;
  c->sample = static_cast<std::uint64_t>(i.sample);
  for (int x = 0; x < 3; ++x) {
    c->v_inv_ref_v[x] = i.v_inv_ref_v[x];
    c->modulation[x] = i.modulation[x];
  }
  c->gates_enabled = i.gates_enabled != 0;
  return true;
}

}  // namespace svoc::io
