// The host half of the split control (docs/CONTROL_DESIGN.md section 13): the S-VOC without its
// instantaneous part and without its own QSGs, run once per exchange on the board's per-phase
// phasors (v_pcc, i_inv, v_grid from the board's QSGs at exchange sample k, plus V_dc and STATUS).
// It computes per phase V*, A = s (X + j w C_ff |v*|) u and s (the board's proportional gain is
// s kp_v) and predicts them to the board sample n0 = k + D at which they take effect: every phasor
// is turned by e^{j w D T_x} (in double), so the transport delay costs no phase; only the slow
// states (oscillators, X, s, setpoints) are D samples old.
//
// The controller behind it is the controller's own code (controller.hpp StepPhasors: oscillators,
// sequence references, voltage regulators and limiter, fault detector, estimator, frequency / Q
// control, island logic, slow protection), built with Ts = the exchange period N T_x.
//
// A lost feedback frame (SplitFeedback::received false): the host extrapolates the last phasors by
// e^{j w N T_x} (the board's phasors turn at w between exchanges) and counts it.
//
// One object; Step() once per exchange is noexcept and allocation-free (svoc-rt can call it from its
// loop); the constructor allocates once (MakeController) and throws std::invalid_argument for a
// controller without a host half (the baseline) or a bad divider / delay.
#pragma once

#include <cstdint>
#include <memory>

#include "rt_app/control/controller.hpp"

namespace svoc::control {

// Board -> host, once per exchange (after the wire's quantisation).
struct SplitFeedback {
  bool received = true;         // false: the frame was lost (the host extrapolates)
  std::uint64_t sample = 0;     // k: the board sample the phasors belong to
  AbcZ v_pcc{}, i_inv{}, v_grid{};  // analytic phasors (V, A peak)
  double v_dc_v = 0.0;
  std::uint16_t status = 0;     // the board's STATUS word
  bool grid_breaker_closed = true;
};

// Host -> board, once per exchange (before the wire's quantisation).
struct SplitCommand {
  std::uint64_t valid_from = 0; // n0 = k + D
  double omega_rad_s = 0.0;
  AbcZ v_ref{};                 // V*(n0)
  AbcZ a{};                     // A(n0)
  Abc scale{};                  // s in [0, 1]; the board's gain is kp_v s
  bool gate_enable = false;
  bool island_integral = false; // the regulator on the board: the island's integral gain
};

struct SplitTiming {
  int divider = 35;             // N: one exchange every N samples of T_x
  int delay_samples = 38;       // D: the reference of sample k is valid from k + D
  double ts_s = 50e-6;          // T_x
};

class SplitHost {
 public:
  SplitHost(ControllerKind kind, const ControllerParams& p, const SplitTiming& timing);

  // One exchange: the board's feedback of sample k -> the reference valid from k + D.
  void Step(const SplitFeedback& fb, SplitCommand* cmd) noexcept;

  Controller& controller() noexcept { return *ctrl_; }
  const Controller& controller() const noexcept { return *ctrl_; }
  const SplitTiming& timing() const noexcept { return timing_; }
  double kp_v() const noexcept { return kp_v_; }
  std::uint64_t exchanges() const noexcept { return exchanges_; }
  std::uint64_t lost_feedback() const noexcept { return lost_feedback_; }
  void Reset() noexcept;

 private:
  std::unique_ptr<Controller> ctrl_;
  SplitTiming timing_;
  double kp_v_ = 0.0;
  PhasorInputs last_{};
  bool have_last_ = false;
  std::uint64_t expected_k_ = 0;
  std::uint64_t exchanges_ = 0, lost_feedback_ = 0;
};

// The controller's parameters for the host half: Ts = N T_x, everything else as given.
ControllerParams SplitHostParams(const ControllerParams& p, int divider);

}  // namespace svoc::control
