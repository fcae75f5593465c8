#include "serial_board_emulator.hpp"

#include "rt_app/runtime/monotonic.hpp"

#include <array>

namespace svoc::board {

bool SerialBoardEmulator::Open(std::string* error) {
  return cfg_.adopt_fd >= 0 ? port_.Adopt(cfg_.adopt_fd, cfg_.baud, error) : port_.Open(cfg_.device, cfg_.baud, error);
}

void SerialBoardEmulator::Send(const std::uint8_t* p, std::size_t n) noexcept {
  // A board UART: wait for room (bounded) rather than drop; a frame is small.
  const std::int64_t deadline = rt::MonotonicNs() + 100000000;
  while (n > 0) {
    const long w = port_.Write(p, n);
    if (w < 0) {
      ++stats_.tx_short;
      return;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    if (n > 0 && rt::MonotonicNs() > deadline) {
      ++stats_.tx_short;
      return;
    }
  }
}

void SerialBoardEmulator::Poll() noexcept {
  std::array<std::uint8_t, 256> buf;
  Decoded d;
  for (;;) {
    const long n = port_.Read(buf.data(), buf.size());
    if (n <= 0) return;
    for (long i = 0; i < n; ++i) {
      const DecodeResult r = dec_.Push(buf[static_cast<std::size_t>(i)], &d);
      if (r == DecodeResult::kPartial) continue;
      if (r != DecodeResult::kOk) {
        logic_.OnRejectedFrame();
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
}

plant::StepStatus SerialBoardEmulator::RunSample() noexcept {
  if (cfg_.before_sample) cfg_.before_sample(cfg_.before_sample_ctx, sample_);
  const plant::PlantMeasurements pm = plant_.Measure();
  meas_ = pm;
  MeasPayload m;
  m.sample = static_cast<std::uint32_t>(sample_);
  m.i_inv_a = pm.i_inv_a;
  m.v_pcc_v = pm.v_pcc_v;
  m.v_grid_v = pm.v_grid_v;
  m.v_dc_v = pm.v_dc_v;
  Poll();
  m.status = logic_.BeginSample(sample_, pm.i_inv_a, pm.v_dc_v);
  std::array<std::uint8_t, kSerialMaxWireBytes> w;
  Send(w.data(), enc_.EncodeMeasurement(m, w.data()));
  if (logic_.now_s() >= next_hb_s_) {
    HeartbeatPayload hb{logic_.state(), kProtocolVersion, static_cast<std::uint32_t>(logic_.now_s() * 1000.0),
                        logic_.rx_errors()};
    Send(w.data(), enc_.EncodeHeartbeat(hb, true, w.data()));
    ++stats_.heartbeats_tx;
    next_hb_s_ = logic_.now_s() + cfg_.heartbeat_period_s;
  }
  FaultPayload fp;
  if (logic_.TakeFaultReport(&fp)) {
    Send(w.data(), enc_.EncodeFault(fp, w.data()));
    ++stats_.faults_tx;
  }
  rt::PollUntil(
      cfg_.command_wait_ns, [this] { Poll(); }, [this] { return logic_.has_command(); },
      [this](std::int64_t left) { port_.WaitReadable(left); });
  const BoardOutput out = logic_.EndSample();
  out_ = out;
  plant::PlantInputs in;
  in.u_inv_v = out.u_leg_v;
  in.gates_enabled = out.gates_enabled;
  ++sample_;
  ++stats_.samples;
  return plant_.Step(in);
}

}  // namespace svoc::board
