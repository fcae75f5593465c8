#include "plant_hil/board_emulator/split_board_emulator.hpp"

#include "io_drivers/board/split_can.hpp"
#include "rt_app/runtime/monotonic.hpp"

namespace svoc::board {

namespace {
bool IsSplitId(std::uint32_t id) noexcept { return id >= core::split_id::kRefClassic0 && id <= core::split_id::kMeasFd; }
}  // namespace

void SplitBoardEmulator::Poll() noexcept {
  CanFrame f;
  while (link_.Receive(&f)) {
    if (IsSplitId(f.id)) {
      if (!cfg_.deliver_at_n0) {
        board_.OnFrame(FromCanFrame(f));
      } else if (held_n_ < kHeldFrames) {
        held_[(held_head_ + held_n_++) % kHeldFrames] = FromCanFrame(f);
      } else {
        ++stats_.held_overflow;
      }
      continue;
    }
    Decoded d;
    const DecodeResult r = dec_.Decode(f, &d);
    if (r == DecodeResult::kOk && d.kind == MsgKind::kCtrlHeartbeat) {
      // A v2 heartbeat for this link mode; another version or mode counts as no heartbeat.
      if (d.hb.proto_version == kProtocolVersionSplit && d.hb.link_mode == link_mode()) {
        board_.OnControllerHeartbeat();
        ++stats_.heartbeats_rx;
      } else {
        ++stats_.heartbeats_wrong_mode;
      }
    } else if (r != DecodeResult::kOk && r != DecodeResult::kPartial) {
      board_.OnRejectedFrame();
      ++stats_.frames_rejected;
    }
  }
}

void SplitBoardEmulator::SendTx(const core::SplitBoardTx& tx) noexcept {
  for (int j = 0; j < tx.n_frames; ++j) link_.Send(ToCanFrame(tx.frames[j]));
  CanFrame f;
  if (tx.heartbeat) {
    const HeartbeatPayload hb{static_cast<NodeState>(tx.hb.state), kProtocolVersionSplit, tx.hb.uptime_ms,
                              tx.hb.rx_errors, link_mode()};
    enc_.EncodeHeartbeat(hb, true, &f);
    link_.Send(f);
  }
  if (tx.fault) {
    const FaultPayload fp{static_cast<FaultCode>(tx.fault_report.code), tx.fault_report.status, tx.fault_report.sample};
    enc_.EncodeFault(fp, &f);
    link_.Send(f);
  }
}

// At n = k + D - 1 the reference answering exchange k (its frames, waited for) goes to the board.
void SplitBoardEmulator::DeliverHeld() noexcept {
  const std::uint32_t div = cfg_.board.divider, d = cfg_.reference_delay_samples;
  if (div == 0 || d < 2 || n_ + 1 < d || (n_ + 1 - d) % div != 0) return;
  const int want = cfg_.board.variant == core::SplitVariant::kFd ? 1 : core::kSplitRefFrames;
  if (!rt::PollUntil(
          cfg_.reference_wait_ns, [this] { Poll(); }, [this, want] { return held_n_ >= want; },
          [this](std::int64_t left) { link_.WaitReadable(left); }))
    ++stats_.waits_timed_out;
  for (int j = 0; j < want && held_n_ > 0; ++j, --held_n_) {
    board_.OnFrame(held_[held_head_]);
    held_head_ = (held_head_ + 1) % kHeldFrames;
  }
}

plant::StepStatus SplitBoardEmulator::RunSample() noexcept {
  const plant::PlantMeasurements m = plant_.Measure();
  float i[3], v[3], g[3];
  for (int x = 0; x < 3; ++x) {
    i[x] = static_cast<float>(m.i_inv_a[static_cast<std::size_t>(x)]);  // the board's ADC: float32
    v[x] = static_cast<float>(m.v_pcc_v[static_cast<std::size_t>(x)]);
    g[x] = static_cast<float>(m.v_grid_v[static_cast<std::size_t>(x)]);
  }
  Poll();
  if (cfg_.deliver_at_n0) DeliverHeld();
  SendTx(board_.BeginSample(n_, i, v, g, static_cast<float>(m.v_dc_v)));
  // Lock-step: at k + D the reference answering exchange k must be in.
  const std::uint32_t div = cfg_.board.divider, d = cfg_.reference_delay_samples;
  if (!cfg_.deliver_at_n0 && div > 0 && n_ >= d && (n_ - d) % div == 0) {
    const std::uint64_t want = (n_ - d) / div + 1;  // references of the exchanges 0 .. (n - D) / div
    auto in = [this, want] {
      const core::SplitRxCounters& c = board_.decoder().counters();
      return c.references + c.rejected() >= want;
    };
    if (!rt::PollUntil(
            cfg_.reference_wait_ns, [this] { Poll(); }, in, [this](std::int64_t left) { link_.WaitReadable(left); }))
      ++stats_.waits_timed_out;
  }
  const core::SplitBoardOutput& o = board_.EndSample();
  plant::PlantInputs pin;
  for (int x = 0; x < 3; ++x) pin.u_inv_v[static_cast<std::size_t>(x)] = o.u_leg_v[x];
  pin.gates_enabled = o.gates_enabled;
  const plant::StepStatus st = plant_.Step(pin);
  if (st != plant::StepStatus::kOk) ++stats_.plant_errors;
  board_.Background();
  ++stats_.samples;
  ++n_;
  return st;
}

}  // namespace svoc::board
