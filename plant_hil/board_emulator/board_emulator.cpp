#include "plant_hil/board_emulator/board_emulator.hpp"

#include "rt_app/runtime/monotonic.hpp"

namespace svoc::board {

plant::StepStatus BoardEmulator::RunSample() noexcept {
  if (cfg_.before_sample) cfg_.before_sample(cfg_.before_sample_ctx, session_.sample());
  meas_ = plant_.Measure();
  link_.Poll(session_);  // heartbeats (and stale commands) that arrived since the last sample
  link_.Send(session_.BeginSample(meas_.values()));
  // Lock-step: wait for the command answering this sample.
  rt::PollUntil(
      cfg_.command_wait_ns, [this] { link_.Poll(session_); }, [this] { return session_.has_command(); },
      [this](std::int64_t left) { link_.WaitReadable(left); });
  const BoardOutput out = session_.EndSample();
  plant::PlantInputs in;
  in.u_inv_v = out.u_leg_v;
  in.gates_enabled = out.gates_enabled;
  const plant::StepStatus st = plant_.Step(in);
  session_.OnPlantStep(st == plant::StepStatus::kOk);
  return st;
}

}  // namespace svoc::board
