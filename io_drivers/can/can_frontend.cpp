#include "can_frontend.hpp"

#include "rt_app/runtime/monotonic.hpp"

#include <algorithm>

namespace svoc::io {

namespace {
constexpr std::uint32_t kSffOnly = 0x7FF | 0x80000000U | 0x40000000U;  // id bits + CAN_EFF_FLAG + CAN_RTR_FLAG
}  // namespace

std::vector<CanFilter> CanFrontEnd::BoardFilters() {
  return {
      {board::id::kBoardFault, kSffOnly},
      {board::id::kBoardHeartbeat, kSffOnly},
      {board::id::kMeasCurrent, kSffOnly & ~0x3u},  // 0x110..0x113
      {board::id::kMeasFd, kSffOnly},
  };
}

bool CanFrontEnd::Open(std::string* error) {
  budget_ = board::ComputeBudget(cfg_.bus, cfg_.exchange_rate_hz);
  if (cfg_.bus.kind != board::LinkKind::kVcan) {
    const bool fd_bus = cfg_.bus.kind == board::LinkKind::kFd;
    if (fd_bus != (cfg_.variant == board::Variant::kFd) || cfg_.bus.kind == board::LinkKind::kSerial) {
      if (error) *error = "bus budget: the bus kind does not match the protocol variant";
      return false;
    }
  }
  if (!budget_.ok) {
    if (error) *error = budget_.message;
    return false;
  }
  CanSocketConfig sc;
  sc.ifname = cfg_.ifname;
  sc.fd = cfg_.variant == board::Variant::kFd;
  sc.filters = BoardFilters();
  sc.rcvbuf_bytes = cfg_.rcvbuf_bytes;
  if (!sock_.Open(sc, error)) return false;
  start_ns_ = rt::MonotonicNs();
  next_hb_ns_ = start_ns_;
  hb_samples_ = static_cast<std::uint64_t>(std::max(1.0, cfg_.heartbeat_period_s * cfg_.exchange_rate_hz));
  return true;
}

void CanFrontEnd::Close() { sock_.Close(); }

void CanFrontEnd::Drain() noexcept {
  CanRxFrame rx;
  board::Decoded d;
  for (int k = 0; k < cfg_.max_frames_per_read; ++k) {
    const CanRxKind kind = sock_.Receive(&rx);
    if (kind == CanRxKind::kNone) break;
    if (kind == CanRxKind::kDown) {
      link_.link_down = true;
      break;
    }
    link_.link_down = false;
    if (kind == CanRxKind::kError) {
      const CanErrorInfo& e = rx.error;
      ++link_.error_frames;
      link_.last_error = e;
      if (e.bus_off) {
        ++link_.bus_off;
        link_.bus_off_now = true;
      }
      if (e.error_passive) ++link_.error_passive;
      if (e.error_warning) ++link_.error_warning;
      if (e.back_to_active) ++link_.back_to_active;
      if (e.rx_overflow) {
        ++link_.controller_overflow;
        ++stats_.rx_dropped;
      }
      if (e.bus_error || e.protocol_violation || e.no_ack) ++link_.bus_errors;
      if (e.restarted) {
        ++link_.restarted;
        link_.bus_off_now = false;
      }
      continue;
    }
    const board::DecodeResult r = dec_.Decode(rx.frame, &d);
    if (r == board::DecodeResult::kPartial) continue;
    if (r != board::DecodeResult::kOk) {
      ++stats_.decode_errors;
      continue;
    }
    switch (d.kind) {
      case board::MsgKind::kMeasurement: {
        const std::uint64_t s = board::ExtendCounter(last_sample_, d.meas.sample, d.meas.sample_bits);
        if (have_sample_ && s != last_sample_ + 1) ++stats_.counter_gaps;
        if (have_pending_) ++stats_.rx_dropped;
        have_sample_ = true;
        last_sample_ = s;
        Measurement& m = pending_;
        m.sample = s;
        m.t_s = static_cast<double>(s) / cfg_.exchange_rate_hz;
        m.i_inv_a = d.meas.i_inv_a;
        m.v_pcc_v = d.meas.v_pcc_v;
        m.v_grid_v = d.meas.v_grid_v;
        m.v_dc_v = d.meas.v_dc_v;
        m.board_status = d.meas.status;
        m.rx_time_ns = rx.stamp_ns;  // the stamp of the frame that completed the measurement
        have_pending_ = true;
        ++stats_.rx;
        break;
      }
      case board::MsgKind::kBoardHeartbeat:
        ++link_.heartbeats_rx;
        link_.last_board_heartbeat = d.hb;
        break;
      case board::MsgKind::kFault:
        ++link_.faults_rx;
        link_.last_fault = d.fault;
        break;
      default:
        break;
    }
  }
  link_.rx = dec_.stats();
  const std::uint64_t kd = sock_.stats().kernel_drops;
  stats_.rx_dropped += kd - last_kernel_drops_;
  last_kernel_drops_ = kd;
}

bool CanFrontEnd::Read(Measurement* m) noexcept {
  Drain();
  if (!have_pending_) return false;
  *m = pending_;
  have_pending_ = false;
  return true;
}

bool CanFrontEnd::WaitReadable(std::int64_t timeout_ns) noexcept {
  return rt::PollUntil(
      timeout_ns, [this] { Drain(); }, [this] { return have_pending_; },
      [this](std::int64_t left) { sock_.WaitReadable(left); });
}

bool CanFrontEnd::Write(const Command& c) noexcept {
  board::CanFrame f;
  const std::int64_t now = rt::MonotonicNs();
  // Heartbeat every heartbeat_period of wall-clock time, and at least every heartbeat_period of
  // sample time (lock-step HIL on simulated time may run faster than real time).
  if (now >= next_hb_ns_ || c.sample >= next_hb_sample_) {
    board::HeartbeatPayload hb;
    hb.state = c.gates_enabled ? board::NodeState::kRunning : board::NodeState::kStandby;
    hb.uptime_ms = static_cast<std::uint32_t>((now - start_ns_) / 1000000);
    const std::uint64_t rej = dec_.stats().rejected();
    hb.rx_errors = static_cast<std::uint8_t>(rej > 255 ? 255 : rej);
    enc_.EncodeHeartbeat(hb, false, &f);
    if (!sock_.Send(f)) ++stats_.tx_dropped;
    next_hb_ns_ = now + static_cast<std::int64_t>(cfg_.heartbeat_period_s * 1e9);
    next_hb_sample_ = c.sample + hb_samples_;
  }
  board::CommandPayload p;
  p.sample = static_cast<std::uint32_t>(c.sample);
  p.mode = cfg_.mode;
  p.ref = cfg_.mode == board::RefMode::kModulation ? c.modulation : c.v_inv_ref_v;
  p.gate_enable = c.gates_enabled;
  enc_.EncodeCommand(p, cfg_.variant, &f);
  const bool ok = sock_.Send(f);
  if (ok) {
    ++stats_.tx;
  } else {
    ++stats_.tx_dropped;
  }
  link_.tx = enc_.stats();
  if (sock_.link_down()) link_.link_down = true;
  return ok;
}

}  // namespace svoc::io
