#include "io_drivers/board/board_session.hpp"

namespace svoc::board {

void BoardSession::OnFrame(const Decoded& d) noexcept {
  if (d.kind == MsgKind::kCommand) {
    logic_.OnCommand(d.cmd);
  } else if (d.kind == MsgKind::kCtrlHeartbeat) {
    ++stats_.heartbeats_rx;
    logic_.OnControllerHeartbeat();
  }
}

BoardTx BoardSession::BeginSample(const SampleValues& v) noexcept {
  BoardTx tx;
  tx.meas.sample = static_cast<std::uint32_t>(sample_);
  tx.meas.values() = v;
  tx.meas.status = logic_.BeginSample(sample_, v.i_inv_a, v.v_dc_v);
  if (logic_.TakeHeartbeat(&tx.hb)) {  // due every heartbeat period of board time (the core's timing)
    tx.heartbeat = true;
    ++stats_.heartbeats_tx;
  }
  if (logic_.TakeFaultReport(&tx.fault_report)) {
    tx.fault = true;
    ++stats_.faults_tx;
  }
  return tx;
}

BoardOutput BoardSession::EndSample() noexcept {
  out_ = logic_.EndSample();
  return out_;
}

void BoardSession::OnPlantStep(bool ok) noexcept {
  if (!ok) ++stats_.plant_errors;
  ++sample_;
  ++stats_.samples;
}

}  // namespace svoc::board
