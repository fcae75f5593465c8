#include "can_board_emulator.hpp"

#include "rt_app/runtime/monotonic.hpp"

#include <array>

namespace svoc::board {

namespace {
constexpr std::uint32_t kSffOnly = 0x7FF | 0x80000000U | 0x40000000U;
}  // namespace

bool CanBoardEmulator::Open(std::string* error) {
  io::CanSocketConfig c;
  c.ifname = cfg_.ifname;
  c.fd = cfg_.variant == Variant::kFd;
  // Controller -> board ids: the heartbeat and the four command ids 0x100..0x103.
  c.filters = {{id::kCtrlHeartbeat, kSffOnly}, {id::kCmdVref, kSffOnly & ~0x3u}};
  return sock_.Open(c, error);
}

void CanBoardEmulator::Send(const CanFrame& f) noexcept {
  if (!sock_.Send(f)) ++stats_.tx_dropped;
}

void CanBoardEmulator::Poll() noexcept {
  io::CanRxFrame rx;
  Decoded d;
  while (sock_.Receive(&rx) == io::CanRxKind::kData) {
    const DecodeResult r = dec_.Decode(rx.frame, &d);
    if (r != DecodeResult::kOk) {
      if (r != DecodeResult::kPartial) logic_.OnRejectedFrame();
      continue;
    }
    if (d.kind == MsgKind::kCommand) {
      logic_.OnCommand(d.cmd);
    } else if (d.kind == MsgKind::kCtrlHeartbeat) {
      ++stats_.heartbeats_rx;
      logic_.OnControllerHeartbeat();
    }
  }
}

plant::StepStatus CanBoardEmulator::RunSample() noexcept {
  if (cfg_.before_sample) cfg_.before_sample(cfg_.before_sample_ctx, sample_);
  meas_ = plant_.Measure();
  MeasPayload m;
  m.sample = static_cast<std::uint32_t>(sample_);
  m.i_inv_a = meas_.i_inv_a;
  m.v_pcc_v = meas_.v_pcc_v;
  m.v_grid_v = meas_.v_grid_v;
  m.v_dc_v = meas_.v_dc_v;
  Poll();  // heartbeats (and stale commands) that arrived since the last sample
  m.status = logic_.BeginSample(sample_, meas_.i_inv_a, meas_.v_dc_v);
  std::array<CanFrame, 4> f{};
  const int n = enc_.EncodeMeasurement(m, cfg_.variant, f.data());
  for (int k = 0; k < n; ++k) Send(f[static_cast<std::size_t>(k)]);
  if (logic_.now_s() >= next_hb_s_) {
    HeartbeatPayload hb{logic_.state(), kProtocolVersion, static_cast<std::uint32_t>(logic_.now_s() * 1000.0),
                        logic_.rx_errors()};
    enc_.EncodeHeartbeat(hb, true, f.data());
    Send(f[0]);
    ++stats_.heartbeats_tx;
    next_hb_s_ = logic_.now_s() + cfg_.heartbeat_period_s;
  }
  FaultPayload fp;
  if (logic_.TakeFaultReport(&fp)) {
    enc_.EncodeFault(fp, f.data());
    Send(f[0]);
    ++stats_.faults_tx;
  }
  // Lock-step: wait for the command answering this sample.
  rt::PollUntil(
      cfg_.command_wait_ns, [this] { Poll(); }, [this] { return logic_.has_command(); },
      [this](std::int64_t left) { sock_.WaitReadable(left); });
  const BoardOutput out = logic_.EndSample();
  out_ = out;
  plant::PlantInputs in;
  in.u_inv_v = out.u_leg_v;
  in.gates_enabled = out.gates_enabled;
  const plant::StepStatus st = plant_.Step(in);
  if (st != plant::StepStatus::kOk) ++stats_.plant_errors;
  ++sample_;
  ++stats_.samples;
  return st;
}

}  // namespace svoc::board
