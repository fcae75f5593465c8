// The controllers behind one interface: the S-VOC of the paper (with or without the feedback
// estimator) and the baseline "existing VOC" of Fig. 1(b) / Fig. 6.
//
// Step(inputs, outputs) runs one Ts sample: measurements in, inverter leg-voltage references out.
// Conventions: types.hpp. Parameters: params.hpp (loaded from config/svoc.toml).
//
// Inputs (ControllerInputs): PCC (capacitor) voltage v_pcc_v (V), inverter (bridge-side inductor)
// current i_inv_a (A, positive out of the inverter), grid-emulator voltage v_grid_v (V, telemetry
// only), dc-link voltage v_dc_v (V, total of both halves), sample counter and time.
// Outputs (ControllerOutputs): leg-voltage reference w.r.t. the dc midpoint v_inv_ref_v (V), the
// same as modulation index in [-1, 1] (v_inv_ref / (v_dc/2)), and gates_enabled.
//
// Modes: after construction or Reset() the controller is SYNCHRONISING for sync_s: gates off, the
// quadrature generators lock onto the PCC voltage; then the positive-sequence oscillator starts on
// the PCC's positive-sequence phasor at nominal amplitude, the integrators start at zero, the applied
// setpoint ramps from zero to the target, and the controller is RUNNING with gates on.
// Protection (protection.hpp) runs first every sample; a trip latches the safe state (gates off,
// zero reference) until ResetTrip(). A non-finite measurement gives the safe state for that sample;
// a repeated or out-of-order sample (sample counter not increasing) holds the previous outputs
// without stepping; both are counted (`bad_input_samples`), and max_bad_samples of them in a row
// trip "stale measurements". A gap in the sample counter is counted (`lost_samples`).
//
// Real-time safety: Step(), SetSetpoint(), telemetry() are noexcept and allocation-free;
// MakeController() (construction) is not.
#pragma once

#include <memory>

#include "rt_app/control/fault_detector.hpp"
#include "rt_app/control/feedback_estimator.hpp"
#include "rt_app/control/frequency_control.hpp"
#include "rt_app/control/nested_loop.hpp"
#include "rt_app/control/params.hpp"
#include "rt_app/control/protection.hpp"
#include "rt_app/control/q_tracking.hpp"
#include "rt_app/control/qsg.hpp"
#include "rt_app/control/setpoints.hpp"
#include "rt_app/control/svoc_reference.hpp"

namespace svoc::control {

enum class ControllerKind : std::uint8_t { kSvoc = 0, kSvocNoEstimator = 1, kBaseline = 2 };
enum class ControllerMode : std::uint8_t { kSynchronising = 0, kRunning = 1, kTripped = 2 };

// "svoc", "svoc-noest", "baseline"; false if unknown.
bool ParseControllerKind(std::string_view name, ControllerKind* out) noexcept;
const char* ControllerKindName(ControllerKind k) noexcept;

struct ControllerInputs {
  std::uint64_t sample = 0;  // sample counter of the measurement
  double t_s = 0.0;          // sample time, s
  Abc v_pcc_v{};             // PCC / capacitor voltage, V
  Abc i_inv_a{};             // inverter-side inductor current, A
  Abc v_grid_v{};            // grid-emulator voltage, V
  double v_dc_v = 0.0;       // total dc-link voltage, V
  bool grid_breaker_closed = true;  // the grid breaker's auxiliary contact: false = islanded (v_grid_v is
                                    // then the grid side of the open breaker)
};

struct ControllerOutputs {
  Abc v_inv_ref_v{};         // leg-voltage reference w.r.t. the dc midpoint, V
  Abc modulation{};          // v_inv_ref / (v_dc / 2), in [-1, 1]
  bool gates_enabled = false;
};

// The split control's host half (split_host.hpp, docs/CONTROL_DESIGN.md section 13): instead of the
// instantaneous samples, the board's per-phase phasors (x' + j qx' from its own QSGs) at the exchange
// sample, once per exchange; the controller then runs with Ts = the exchange period.
struct PhasorInputs {
  std::uint64_t sample = 0;  // exchange counter (increasing)
  double t_s = 0.0;
  AbcZ v_pcc{};              // V peak, analytic
  AbcZ i_inv{};              // A peak, analytic
  AbcZ v_grid{};             // V peak, analytic
  double v_dc_v = 0.0;
  bool grid_breaker_closed = true;
};

// What the board's inner loop needs per phase (core::SplitReference before the prediction to n0):
// the analytic voltage reference V*, the limited slow current reference A = s (X + j w C_ff |v*|) u,
// the limiter's scale s (the board's proportional gain is s kp_v), and the oscillator's frequency.
struct PhasorOutputs {
  AbcZ v_ref{};
  AbcZ a{};
  Abc scale{};
  double omega_rad_s = 0.0;
  bool gates_enabled = false;
  bool island_integral = false;  // the voltage loops run the island's integral gain (island.hpp)
};

struct Telemetry {
  ControllerMode mode = ControllerMode::kSynchronising;
  double freq_hz = 0.0;                 // frequency of the positive-sequence oscillator
  double f_grid_hz = 0.0;               // grid frequency from the measured grid voltage (20 ms low-pass)
  double slip_cycles = 0.0;             // accumulated slip of the oscillator against the grid, turns
  AbcZ v_ref{};                         // v*_x (analytic, V peak)
  Sequences v_seq{};                    // oscillator outputs (phase a of each sequence, V peak)
  Sequences i_fb_seq{};                 // feedback c+, c-, c0 (A peak)
  Abc p_w{}, q_var{};                   // per-phase P, Q at the PCC from the QSG (W, var)
  Abc v_pcc_rms_v{}, i_inv_rms_a{};     // per-phase amplitudes from the QSG, rms
  Abc i_ref_a{};                        // instantaneous current reference
  Abc i_ref_dq_pk_a{};                  // |limited sync-frame current reference|, A peak
  std::array<bool, 3> limiting{};       // current limiter active
  std::array<bool, 3> faulty{};         // fault detector flags
  EstimatorMode estimator = EstimatorMode::kOff;
  PowerSetpoint setpoint_target{}, setpoint_applied{};
  std::uint64_t bad_input_samples = 0;
  std::uint64_t lost_samples = 0;       // sum of gaps in the sample counter
  std::uint64_t rejected_setpoints = 0;
  TripInfo trip{};                      // the latched trip, if any
  bool islanded = false;                // the last sample's grid breaker was open
  bool resync_active = false;           // resynchronising to the grid side of the breaker (island.hpp)
  double resync_offset_w = 0.0;         // its P* offset per phase, W
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual void Step(const ControllerInputs& in, ControllerOutputs* out) noexcept = 0;
  // Validates and (if valid) sets the target; the applied value ramps to it. Invalid: nothing changes.
  virtual SetpointCheck SetSetpoint(const PowerSetpoint& sp) noexcept = 0;
  virtual const Telemetry& telemetry() const noexcept = 0;
  virtual void Reset() noexcept = 0;
  // Operator reset of a latched trip: clears it and restarts from synchronisation. Returns false
  // (and does nothing) if nothing was tripped.
  virtual bool ResetTrip() noexcept = 0;
  // A trip detected outside Step (measurement timeout, RT overrun): latches exactly like a protection
  // trip (gates off until ResetTrip). Ignored if already tripped (the first cause is kept).
  virtual void TripExternal(const TripInfo& t) noexcept = 0;
  virtual ControllerKind kind() const noexcept = 0;
  // Islanded: resynchronise the island to the grid side of the open breaker (island.hpp) while on.
  // Controllers without islanding support ignore it.
  virtual void SetResync(bool on) noexcept { (void)on; }
  // The host half of the split (split_host.hpp): one step on the board's phasors, for a controller
  // built with Ts = the exchange period. False (safe outputs) for a controller without a host half.
  virtual bool StepPhasors(const PhasorInputs& in, PhasorOutputs* out) noexcept {
    (void)in;
    *out = PhasorOutputs{};
    return false;
  }
};

// Builds a controller (NOT real-time safe: allocates once; nothing allocates afterwards).
std::unique_ptr<Controller> MakeController(ControllerKind kind, const ControllerParams& p);

}  // namespace svoc::control
