#include "rt_app/sim/split_bench.hpp"

#include <cmath>
#include <stdexcept>

namespace svoc::sim {
namespace {

board::core::BoardRegulatorConfig RegulatorCfg(const control::ControllerParams& cp) {
  board::core::BoardRegulatorConfig c;
  const control::Complex ki = std::polar(cp.loop.ki_v, -cp.loop.ki_v_rotation_deg * control::kPi / 180.0);
  const control::Complex ki_isl = std::polar(cp.island.ki_v, -cp.island.ki_v_rotation_deg * control::kPi / 180.0);
  c.ts_s = static_cast<float>(cp.ts_s);
  c.kp_v = static_cast<float>(cp.loop.kp_v);
  c.ki_re = static_cast<float>(ki.real());
  c.ki_im = static_cast<float>(ki.imag());
  c.ki_island_re = static_cast<float>(ki_isl.real());
  c.ki_island_im = static_cast<float>(ki_isl.imag());
  c.k_aw = static_cast<float>(cp.loop.k_aw);
  c.c_ff_f = static_cast<float>(cp.loop.c_ff_f);
  c.i_max_pk_a = static_cast<float>(control::kSqrt2 * cp.loop.i_max_rms_a);
  return c;
}

board::core::SplitMode ModeFor(const SplitLinkOptions& opt, const board::SplitExchange& ex, double ts_s) {
  switch (opt.mode) {
    case SplitLinkOptions::Mode::kSlowOnHost: return board::core::SplitMode::kSlowOnHost;
    case SplitLinkOptions::Mode::kRegulatorOnBoard: return board::core::SplitMode::kRegulatorOnBoard;
    default: return board::ChooseSplitMode(ex, ts_s, opt.slow_path_budget_s);
  }
}

board::core::SplitConfig SplitCfg(const control::ControllerParams& cp, const board::SplitExchange& ex, int hold,
                                  board::core::SplitMode mode) {
  board::core::SplitConfig c;
  c.mode = mode;
  c.reg = RegulatorCfg(cp);
  c.ts_s = static_cast<float>(cp.ts_s);
  c.kp_i = static_cast<float>(cp.loop.kp_i);
  c.i_max_pk_a = static_cast<float>(control::kSqrt2 * cp.loop.i_max_rms_a);
  c.max_hold_samples = static_cast<std::uint32_t>(hold * ex.divider);
  return c;
}

board::core::QsgConfig QsgCfg(const control::ControllerParams& cp) {
  board::core::QsgConfig c;
  c.k = static_cast<float>(cp.qsg.k);
  c.k_dc = static_cast<float>(cp.qsg.k_dc);
  c.ts_s = static_cast<float>(cp.ts_s);
  c.retune_rad_s = static_cast<float>(2.0 * control::kPi * cp.qsg.retune_hz);
  return c;
}

control::Complex Z(const double p[2]) { return {p[0], p[1]}; }

}  // namespace

board::SplitExchange SplitExchangeFor(const SplitLinkOptions& opt, double ts_s) {
  const std::vector<board::BusFrame> frames =
      opt.frames.empty() ? board::SplitFrames(opt.link.bus.kind) : opt.frames;
  board::SplitExchange ex = board::ChooseSplitExchange(opt.link.bus, frames, ts_s, opt.host_allowance_s);
  if (!ex.ok) throw std::invalid_argument("link " + opt.link.text + ": " + ex.reason);
  return ex;
}

SplitBench::SplitBench(control::ControllerKind kind, const control::ControllerParams& cp, const SplitLinkOptions& opt)
    : ts_s_(cp.ts_s),
      exchange_(SplitExchangeFor(opt, cp.ts_s)),
      opt_(opt),
      mode_(ModeFor(opt, exchange_, cp.ts_s)),
      host_(kind, cp, control::SplitTiming{exchange_.divider, exchange_.delay_samples, cp.ts_s}),
      core_(board::core::Config{}),
      qsg_(QsgCfg(cp)),
      split_(SplitCfg(cp, exchange_, opt.hold_exchanges, mode_)),
      kp_v_(static_cast<float>(cp.loop.kp_v)),
      variant_(opt.link.bus.kind == board::LinkKind::kFd ? board::core::SplitVariant::kFd : board::core::SplitVariant::kClassic),
      rng_(opt.seed) {
  if (opt.hold_exchanges < 1 || opt.hold_exchanges > 100)
    throw std::invalid_argument("split hold_exchanges " + std::to_string(opt.hold_exchanges) + ": allowed 1..100");
  qsg_.Retune(static_cast<float>(2.0 * control::kPi * cp.f_n_hz));
}

void SplitBench::Exchange(std::uint64_t k, std::uint16_t status, float v_dc) {
  board::core::SplitMeasurement up;
  up.k = static_cast<std::uint32_t>(k);
  up.status = status;
  up.v_dc_v = v_dc;
  for (int x = 0; x < 3; ++x) {
    up.i_inv[x] = qsg_.phasor(x);
    up.v_pcc[x] = qsg_.phasor(3 + x);
    up.v_grid[x] = qsg_.phasor(6 + x);
  }
  control::SplitFeedback fb;
  fb.received = !(opt_.loss_up > 0.0 && uni_(rng_) < opt_.loss_up);
  if (fb.received) {
    const board::SplitFeedbackMsg q = board::QuantizeSplitFeedback(up, variant_, last_k_);
    fb.sample = q.sample;
    for (int x = 0; x < 3; ++x) {
      fb.v_pcc[x] = Z(q.v_pcc[x]);
      fb.i_inv[x] = Z(q.i_inv[x]);
      fb.v_grid[x] = Z(q.v_grid[x]);
    }
    fb.v_dc_v = q.v_dc_v;
    fb.status = q.status;
    last_k_ = q.sample;
    if ((q.status & board::core::status::kTripLatched) != 0) {
      host_.controller().TripExternal({control::TripCause::kBoardTrip, -1, double(q.status), 0.0, host_.exchanges()});
    }
  } else {
    ++lost_up_;
  }
  control::SplitCommand cmd;
  host_.Step(fb, &cmd);
  const double t = static_cast<double>(k) * ts_s_;
  const bool outage = opt_.outage_down_t0_s >= 0.0 && t >= opt_.outage_down_t0_s && t < opt_.outage_down_t0_s + opt_.outage_down_s;
  const bool random_loss = opt_.loss_down > 0.0 && uni_(rng_) < opt_.loss_down;
  if (outage || random_loss) {
    ++lost_down_;
    return;
  }
  board::SplitReferenceMsg msg;
  msg.valid_from = cmd.valid_from;
  msg.omega_rad_s = cmd.omega_rad_s;
  msg.gate_enable = cmd.gate_enable;
  for (int x = 0; x < 3; ++x) {
    msg.v_re[x] = cmd.v_ref[x].real();
    msg.v_im[x] = cmd.v_ref[x].imag();
    msg.a_re[x] = cmd.a[x].real();
    msg.a_im[x] = cmd.a[x].imag();
    msg.scale[x] = cmd.scale[x];
  }
  // It arrives within the worst-case latency, i.e. by n0; the board decodes it against its counter then.
  const std::uint64_t arrival = cmd.valid_from;
  board::core::SplitReference ref = board::QuantizeSplitReference(msg, kp_v_, variant_, arrival);
  ref.island_integral = cmd.island_integral;
  in_flight_.push_back({arrival, ref});
}

plant::PlantInputs SplitBench::Step(std::uint64_t k, const plant::PlantMeasurements& m) {
  float i[3], v[3], g[3];
  for (int x = 0; x < 3; ++x) {
    i[x] = static_cast<float>(m.i_inv_a[x]);
    v[x] = static_cast<float>(m.v_pcc_v[x]);
    g[x] = static_cast<float>(m.v_grid_v[x]);
  }
  const float v_dc = static_cast<float>(m.v_dc_v);
  const std::uint16_t status = core_.BeginSample(k, i, v_dc);
  if (k % 200 == 0) core_.OnControllerHeartbeat();  // the host's 100 Hz heartbeat
  board::core::Heartbeat hb;
  board::core::FaultReport fr;
  (void)core_.HeartbeatDue(&hb);
  (void)core_.TakeFaultReport(&fr);
  if (core_.latched() && !was_latched_) ++board_trips_;
  was_latched_ = core_.latched();
  while (!in_flight_.empty() && in_flight_.front().arrival <= k) {
    const board::core::SplitReference& r = in_flight_.front().ref;
    if (split_.OnReference(r) && qsg_.NeedsRetune(r.omega_rad_s)) qsg_.Retune(r.omega_rad_s);
    in_flight_.pop_front();
  }
  qsg_.Step(i, v, g);
  if (k % static_cast<std::uint64_t>(exchange_.divider) == 0) Exchange(k, status, v_dc);
  board::core::Phasor z[3];
  for (int x = 0; x < 3; ++x) z[x] = qsg_.phasor(3 + x);
  const board::core::SplitOutput& o = split_.Step(k, i, v, v_dc, z);
  plant::PlantInputs in;
  in.gates_enabled = o.gate_request && !split_.stale() && core_.gates_allowed();
  for (int x = 0; x < 3; ++x) in.u_inv_v[x] = in.gates_enabled ? static_cast<double>(o.u_leg_v[x]) : 0.0;
  return in;
}

SplitStats SplitBench::stats() const {
  SplitStats s;
  s.link = opt_.link.text;
  s.divider = exchange_.divider;
  s.delay_samples = exchange_.delay_samples;
  s.mode = mode_ == board::core::SplitMode::kRegulatorOnBoard ? "regulator-on-board" : "slow-on-host";
  s.rate_hz = exchange_.rate_hz;
  s.latency_s = exchange_.latency_s;
  s.load = exchange_.load;
  s.exchanges = host_.exchanges();
  s.lost_up = lost_up_;
  s.lost_down = lost_down_;
  s.stale_samples = split_.stale_samples();
  s.board_trips = board_trips_;
  s.board_status = core_.status();
  return s;
}

}  // namespace svoc::sim
