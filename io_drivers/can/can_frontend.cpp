#include "io_drivers/can/can_frontend.hpp"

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

CanFrontEnd::CanFrontEnd(CanFrontEndConfig cfg) : cfg_(std::move(cfg)),
      session_(board::HostSessionConfig{cfg_.mode, cfg_.heartbeat_period_s, cfg_.exchange_rate_hz, 0.0}) {}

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
  session_.Start(rt::MonotonicNs());
  return true;
}

void CanFrontEnd::Close() { sock_.Close(); }

void CanFrontEnd::OnErrorFrame(const CanErrorInfo& e) noexcept {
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
    session_.CountRxDropped(1);
  }
  if (e.bus_error || e.protocol_violation || e.no_ack) ++link_.bus_errors;
  if (e.restarted) {
    ++link_.restarted;
    link_.bus_off_now = false;
  }
}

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
      OnErrorFrame(rx.error);
      continue;
    }
    const board::DecodeResult r = dec_.Decode(rx.frame, &d);
    if (r == board::DecodeResult::kOk) {
      session_.OnFrame(d, rx.stamp_ns);  // the stamp of the frame that completed a measurement
    } else if (r != board::DecodeResult::kPartial) {
      session_.OnRejected();
    }
  }
  link_.rx = dec_.stats();
  static_cast<board::HostLinkRx&>(link_) = session_.rx();
  const std::uint64_t kd = sock_.stats().kernel_drops;
  session_.CountRxDropped(kd - last_kernel_drops_);
  last_kernel_drops_ = kd;
}

bool CanFrontEnd::Read(Measurement* m) noexcept {
  Drain();
  return session_.TakeMeasurement(m);
}

bool CanFrontEnd::WaitReadable(std::int64_t timeout_ns) noexcept {
  return rt::PollUntil(
      timeout_ns, [this] { Drain(); }, [this] { return session_.has_measurement(); },
      [this](std::int64_t left) { sock_.WaitReadable(left); });
}

bool CanFrontEnd::Write(const Command& c) noexcept {
  board::CanFrame f;
  const board::HostTx tx = session_.OnCommand(c, rt::MonotonicNs(), dec_.stats().rejected());
  if (tx.heartbeat) {
    enc_.EncodeHeartbeat(tx.hb, false, &f);
    session_.OnHeartbeatSent(sock_.Send(f));
  }
  enc_.EncodeCommand(tx.cmd, cfg_.variant, &f);
  const bool ok = sock_.Send(f);
  session_.OnCommandSent(ok);
  link_.tx = enc_.stats();
  if (sock_.link_down()) link_.link_down = true;
  return ok;
}

}  // namespace svoc::io
