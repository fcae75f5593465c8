// svoc-rt's control cycle: what the RT thread does per wake-up of the cyclic runner.
//
//   measurement -> StreamSupervisor (stream_supervisor.hpp) -> refuse | repeat | step
//     step:   operator resets, scenario setpoints, queued SVOC_SETPOINTs, Controller::Step, the
//             overrun policy's safe state, one command, telemetry for the service thread
//     repeat: through the controller (it holds its outputs), the last command re-sent
//   no measurement (wall clock: a period; lock-step: a wait that timed out) -> resets are judged,
//     the supervisor's watchdog, and (wall clock) the last command is re-sent
// Every trip the supervisor asks for is latched in the controller and the last command becomes the
// safe state. Real-time safe: noexcept, allocation-free, no locks; time comes from the node's clock.
#pragma once

#include <cstdint>

#include "io_drivers/frontend.hpp"
#include "rt_app/app/node_shared.hpp"
#include "rt_app/app/stream_supervisor.hpp"
#include "rt_app/control/controller.hpp"
#include "rt_app/runtime/cyclic_runner.hpp"

namespace svoc::sim {
class SetpointPlayer;
}

namespace svoc::app {

struct ControlCycleConfig {
  double ts_s = 50e-6;
  bool lockstep = true;
  int telemetry_decimate = 20;   // SVOC_TELEM: every n-th sample
  bool telemetry_full = false;   // SVOC_TELEM_FULL: every sample
  bool telemetry_live = false;   // SVOC_TELEM at all (an ops bus)
  std::uint64_t stop_after = 0;  // stop after this many samples stepped (0: no limit)
  // A microgrid run's inverter: before start_sample every measurement is answered with the gates
  // off and the controller is not stepped (its start, as in the in-process run); with microgrid the
  // plant's breaker / resync bits of board_status go to the controller (grid_breaker_closed, SetResync).
  std::uint64_t start_sample = 0;
  bool microgrid = false;
};

class ControlCycle {
 public:
  ControlCycle(const ControlCycleConfig& cfg, const StreamSupervisorConfig& scfg, control::Controller& ctrl,
               sim::SetpointPlayer* setpoints, io::FrontEnd& fe, rt::CyclicRunner& runner, const rt::CycleClock& clock,
               NodeShared& shared) noexcept
      : cfg_(cfg), sup_(scfg), ctrl_(&ctrl), setpoints_(setpoints), fe_(&fe), runner_(&runner), clock_(&clock), sh_(&shared) {}

  // One cycle of the runner. Sets ctx.stop when the cycle stepped its stop_after-th sample.
  void OnCycle(rt::CycleContext& ctx) noexcept;
  // Lock-step: a wait for a measurement timed out.
  void OnTimeout() noexcept;
  // Called on the RT thread just before the stop_after-th sample's command is sent: the end of the run
  // is decided before the peer can answer that command (the plant then ends its run and says so; with
  // inline I/O its announcement can arrive before this cycle returns). Must be RT-safe.
  using EndHook = void (*)(void* arg) noexcept;
  void SetEndHook(EndHook hook, void* arg) noexcept {
    end_hook_ = hook;
    end_arg_ = arg;
  }

  std::uint64_t samples() const noexcept { return samples_; }
  const StreamSupervisor& supervisor() const noexcept { return sup_; }

 private:
  void OnSilence() noexcept;
  void Repeat(const io::Measurement& m, const rt::CycleContext& ctx) noexcept;
  void Step(const io::Measurement& m, rt::CycleContext& ctx) noexcept;
  void Idle(const io::Measurement& m, rt::CycleContext& ctx) noexcept;  // before start_sample
  void Finish(const io::Command& c, const io::Measurement& m, rt::CycleContext& ctx) noexcept;
  void ApplySetpoints(std::uint64_t sample) noexcept;
  void PushTelemetry(const io::Measurement& m, const rt::CycleContext& ctx) noexcept;
  void HandleResets(std::int64_t sample) noexcept;
  void Trip(const TripRequest& t) noexcept;
  void Send(const io::Command& c) noexcept;
  void SetInputs(const io::Measurement& m) noexcept;

  ControlCycleConfig cfg_;
  StreamSupervisor sup_;
  control::Controller* ctrl_;
  sim::SetpointPlayer* setpoints_;
  io::FrontEnd* fe_;
  rt::CyclicRunner* runner_;
  const rt::CycleClock* clock_;
  NodeShared* sh_;
  control::ControllerInputs in_;
  control::ControllerOutputs out_;
  io::Command last_cmd_{};
  TelemetrySample ts_sample_;
  std::int64_t full_seq_ = 0, live_seq_ = 0;
  std::uint64_t samples_ = 0;
  EndHook end_hook_ = nullptr;
  void* end_arg_ = nullptr;
};

}  // namespace svoc::app
