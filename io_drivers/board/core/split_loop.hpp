// The board's half of the split control (docs/CONTROL_DESIGN.md section 13): every sample, on the
// board's own ADC values, per phase
//   - the host's reference advanced to this sample: the analytic voltage reference V* and the slow
//     current reference A (the host's limited integral + capacitor feed-forward, rotated into the
//     stationary frame) are phasors of the oscillator, valid from sample n0 and turning at omega;
//     the board rotates them by e^{j omega T_x} each sample (one complex multiply),
//   - the proportional voltage path on the INSTANTANEOUS error (it damps the LCL resonance, which
//     the exchange rate cannot reach) with the host's limiter scale s folded into its gain,
//   - the instantaneous current-reference clamp |i_ref| <= sqrt2 Imax (the hardware-speed limit),
//   - the inner current loop with its PCC-voltage feed-forward, v = v_pcc + kp_i (i_ref - i),
//   - the modulator: m = clamp(v / (V_dc/2), -1, 1), the leg voltage m V_dc/2 and the duty (1 + m)/2.
// This is the controller's per-phase inner loop (rt_app/control/nested_loop.hpp: CurrentReference,
// CurrentLoop; the modulator of controller.cpp) in float32, rearranged so that the board needs only
// the phasors: i_ref = clamp(s kp_v (Re V* - v_pcc) + Re A), A = s (X + j w C_ff |v*|) u.
// A reference not refreshed for max_hold_samples is stale: the board's leg references go to zero and
// stale() says so (the caller disables the gates, board_core.hpp's trips stay in force).
// Freestanding (README.md here): no heap, no exceptions, no OS; <stdint.h> only.
#pragma once

#include <stdint.h>

#include "io_drivers/board/core/board_qsg.hpp"
#include "io_drivers/board/core/board_regulator.hpp"

namespace svoc::board::core {

// Where the per-phase voltage regulator runs (docs/CONTROL_DESIGN.md 13.2, 13.9):
//   kSlowOnHost       the host sends V*, A = s (X + j w C_ff |v*|) u and s kp_v (the regulator on the host);
//   kRegulatorOnBoard the host sends V* only (plus omega, n0, gate and the island flag); the board runs
//                     BoardRegulator every sample on its QSG's v_pcc phasor (PhaseReference's a and
//                     kp_v_s are unused).
enum class SplitMode : uint8_t { kSlowOnHost = 0, kRegulatorOnBoard = 1 };

// One phase of the host's reference, valid at sample valid_from (SplitReference).
struct PhaseReference {
  float v_re = 0.0f, v_im = 0.0f;  // V* (analytic, V peak): v*(n) = Re(V* e^{j omega (n - n0) T_x})
  float a_re = 0.0f, a_im = 0.0f;  // A = s (X + j w C_ff |v*|) u (A peak, stationary analytic)
  float kp_v_s = 0.0f;             // s * kp_v (A/V): the proportional voltage gain times the limiter scale
};

// Host -> board, once per exchange.
struct SplitReference {
  uint64_t valid_from = 0;         // n0: the board sample the phasors are valid at
  float omega_rad_s = 0.0f;        // the oscillator's frequency (the phasors turn at it)
  PhaseReference ph[3];
  bool gate_enable = false;
  bool island_integral = false;    // kRegulatorOnBoard: the island's integral gain (the host's island logic)
};

struct SplitConfig {
  float ts_s = 50e-6f;             // T_x
  float kp_i = 12.0f;              // V/A, the inner current loop
  float i_max_pk_a = 14.142136f;   // sqrt2 Imax, the instantaneous current-reference clamp
  uint32_t max_hold_samples = 64;  // a reference older than this (from its n0) is stale
  SplitMode mode = SplitMode::kSlowOnHost;
  BoardRegulatorConfig reg{};      // kRegulatorOnBoard only
};

struct SplitOutput {
  float i_ref_a[3] = {0.0f, 0.0f, 0.0f};
  float m[3] = {0.0f, 0.0f, 0.0f};       // modulation index in [-1, 1]
  float u_leg_v[3] = {0.0f, 0.0f, 0.0f}; // m V_dc/2 (to the dc midpoint)
  float duty[3] = {0.5f, 0.5f, 0.5f};    // PWM duty in [0, 1]
  bool gate_request = false;             // the host asked for the gates and the reference is fresh
};

class SplitLoop {
 public:
  constexpr explicit SplitLoop(const SplitConfig& cfg = SplitConfig{}) noexcept : cfg_(cfg), reg_(cfg.reg) {}

  // A new reference (decoded, checked). It takes over at its n0 (or at once if n0 is already past:
  // the phasors are then turned forward to the present sample). Up to three wait for their n0 (the
  // exchanges pipeline when the latency exceeds the exchange period); a fourth replaces the newest
  // pending one. Returns false for one older than the newest pending or in force.
  bool OnReference(const SplitReference& r) noexcept;
  // Sample n: the ADC values (A, V; v_pcc to the dc midpoint; V_dc total) -> the leg references.
  const SplitOutput& Step(uint64_t sample, const float i_inv_a[3], const float v_pcc_v[3], float v_dc_v) noexcept;
  // The same with the board QSG's v_pcc phasors of this sample (z_pcc[x] = BoardQsg::phasor(3 + x)),
  // which kRegulatorOnBoard needs (kSlowOnHost ignores them; the overload above passes zeros).
  const SplitOutput& Step(uint64_t sample, const float i_inv_a[3], const float v_pcc_v[3], float v_dc_v,
                          const Phasor z_pcc[3]) noexcept;
  const BoardRegulator& regulator() const noexcept { return reg_; }

  bool active() const noexcept { return active_; }
  bool stale() const noexcept { return stale_; }
  uint64_t references() const noexcept { return references_; }
  uint64_t stale_samples() const noexcept { return stale_samples_; }
  const SplitOutput& output() const noexcept { return out_; }
  // GATE_ENABLE of the reference in force (meaningful while active()).
  bool gate_enable() const noexcept { return buf_[cur_].gate_enable; }
  const SplitConfig& config() const noexcept { return cfg_; }
  // The phasors in force (at the last Step's sample), for tests and telemetry.
  const PhaseReference& phase(int x) const noexcept { return buf_[cur_].ph[x]; }

 private:
  void Activate() noexcept;
  void Rotate() noexcept;

  SplitConfig cfg_;
  // The reference in force (buf_[cur_]) and up to kSlots - 1 pending ones after it in the ring, in
  // n0 order (several are pending when the latency D exceeds the exchange period): no copy to take over.
  static constexpr uint8_t kSlots = 4;
  SplitReference buf_[kSlots]{};
  uint8_t cur_ = 0;
  uint8_t pending_ = 0;          // pending references: slots cur_ + 1 .. cur_ + pending_ (mod kSlots)
  bool active_ = false;
  bool stale_ = false;
  uint64_t at_ = 0;              // the sample cur_'s phasors are valid at
  float rot_re_ = 1.0f, rot_im_ = 0.0f;  // e^{j omega T_x}
  uint64_t references_ = 0, stale_samples_ = 0;
  SplitOutput out_{};
  BoardRegulator reg_;
};

}  // namespace svoc::board::core
