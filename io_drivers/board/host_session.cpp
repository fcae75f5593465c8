#include "io_drivers/board/host_session.hpp"

#include <algorithm>

namespace svoc::board {

HostSession::HostSession(const HostSessionConfig& cfg) noexcept : cfg_(cfg) {
  const double samples_per_hb = cfg_.exchange_rate_hz > 0.0 ? cfg_.heartbeat_period_s * cfg_.exchange_rate_hz
                                                            : cfg_.heartbeat_period_s / cfg_.sample_period_s;
  hb_samples_ = static_cast<std::uint64_t>(std::max(1.0, samples_per_hb));
}

void HostSession::Start(std::int64_t now_ns) noexcept {
  start_ns_ = now_ns;
  next_hb_ns_ = now_ns;
}

void HostSession::OnFrame(const Decoded& d, std::int64_t rx_ns) noexcept {
  switch (d.kind) {
    case MsgKind::kMeasurement: {
      const std::uint64_t s = ExtendCounter(last_sample_, d.meas.sample, d.meas.sample_bits);
      if (have_sample_ && s != last_sample_ + 1) ++stats_.counter_gaps;
      if (have_pending_) ++stats_.rx_dropped;  // overwritten before the RT thread read it
      have_sample_ = true;
      last_sample_ = s;
      io::Measurement& m = pending_;
      m.sample = s;
      m.t_s = cfg_.exchange_rate_hz > 0.0 ? static_cast<double>(s) / cfg_.exchange_rate_hz
                                          : static_cast<double>(s) * cfg_.sample_period_s;
      m.values() = d.meas.values();
      m.board_status = d.meas.status;
      m.rx_time_ns = rx_ns;
      have_pending_ = true;
      ++stats_.rx;
      break;
    }
    case MsgKind::kBoardHeartbeat:
      ++rx_.heartbeats_rx;
      rx_.last_board_heartbeat = d.hb;
      break;
    case MsgKind::kFault:
      ++rx_.faults_rx;
      rx_.last_fault = d.fault;
      break;
    default:
      break;  // commands / controller heartbeats are not for us
  }
}

bool HostSession::TakeMeasurement(io::Measurement* m) noexcept {
  if (!have_pending_) return false;
  *m = pending_;
  have_pending_ = false;
  return true;
}

HostTx HostSession::OnCommand(const io::Command& c, std::int64_t now_ns, std::uint64_t rx_rejected) noexcept {
  HostTx tx;
  if (now_ns >= next_hb_ns_ || c.sample >= next_hb_sample_) {
    tx.heartbeat = true;
    tx.hb.state = c.gates_enabled ? NodeState::kRunning : NodeState::kStandby;
    tx.hb.uptime_ms = static_cast<std::uint32_t>((now_ns - start_ns_) / 1000000);
    tx.hb.rx_errors = static_cast<std::uint8_t>(rx_rejected > 255 ? 255 : rx_rejected);
    next_hb_ns_ = now_ns + static_cast<std::int64_t>(cfg_.heartbeat_period_s * 1e9);
    next_hb_sample_ = c.sample + hb_samples_;
  }
  tx.cmd.sample = static_cast<std::uint32_t>(c.sample);
  tx.cmd.mode = cfg_.mode;
  tx.cmd.ref = cfg_.mode == RefMode::kModulation ? c.modulation : c.v_inv_ref_v;
  tx.cmd.gate_enable = c.gates_enabled;
  return tx;
}

void HostSession::OnHeartbeatSent(bool ok) noexcept {
  if (!ok) ++stats_.tx_dropped;
}

void HostSession::OnCommandSent(bool ok) noexcept {
  if (ok) {
    ++stats_.tx;
  } else {
    ++stats_.tx_dropped;
  }
}

}  // namespace svoc::board
