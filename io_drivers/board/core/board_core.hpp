// The gate-driver board's portable core, per-sample mode (docs/BOARD_PROTOCOL.md section 5): gate
// enable logic, the missed-command watchdog, the hardware-speed trips (overcurrent per phase with
// latch, dc-link over/undervoltage, heartbeat timeout), the re-arm by a GATE_ENABLE 0 -> 1 edge, the
// status word, the board heartbeat and the fault report with its repeat, and the counters.
//
// Freestanding C++ (io_drivers/board/core/README.md): no heap, no exceptions, no RTTI, no OS, no
// standard library beyond <stdint.h>; float32 for every physical value. Time is the sample counter
// (board time = sample * T_x), so it runs the same on an MCU's PWM interrupt, lock-step on simulated
// time (svoc-board-emu) or on a test's fake clock.
//
// References pass through in the protocol's representation (int16 raw: 0.01 V or 1e-4 of the
// modulation index): the core decides (accept, hold, clamp, gates) in float32 and never rewrites a
// reference's value; the caller turns the raw value it applies into its PWM compare (Output::duty)
// or, in the emulator, into the plant's leg voltage.
//
// Per sample n:  BeginSample(n, i, vdc) -> the status word for measurement n
//                HeartbeatDue() / TakeFaultReport() -> the frames to send with it
//                OnCommand() / OnControllerHeartbeat() / OnRejectedFrame() as frames arrive
//                EndSample() -> what is applied over [n, n + 1)
#pragma once

#include <stdint.h>

namespace svoc::board::core {

// STATUS bits (16 bits on the wire; the same values as io_drivers/board/board_protocol.hpp).
namespace status {
inline constexpr uint16_t kGatesEnabled = 1u << 0;
inline constexpr uint16_t kTripOcA = 1u << 1;
inline constexpr uint16_t kTripOcB = 1u << 2;
inline constexpr uint16_t kTripOcC = 1u << 3;
inline constexpr uint16_t kTripDcOv = 1u << 4;
inline constexpr uint16_t kTripDcUv = 1u << 5;
inline constexpr uint16_t kTripCmdTimeout = 1u << 6;
inline constexpr uint16_t kTripHbTimeout = 1u << 7;
inline constexpr uint16_t kCmdMissed = 1u << 8;
inline constexpr uint16_t kCmdRejected = 1u << 9;
inline constexpr uint16_t kRefSaturated = 1u << 10;
inline constexpr uint16_t kTripLatched = 1u << 13;
}  // namespace status

enum class Fault : uint8_t { kNone = 0, kOvercurrent = 1, kDcOvervoltage = 2, kCmdTimeout = 4, kHbTimeout = 5 };
enum class State : uint8_t { kInit = 0, kStandby = 1, kRunning = 2, kFault = 3 };
enum class RefMode : uint8_t { kVoltage = 0, kModulation = 1 };

// The protocol's scaling of a reference (physical = raw * lsb).
inline constexpr float kVoltPerLsb = 0.01f;
inline constexpr float kModulationPerLsb = 1e-4f;
inline constexpr int16_t kModulationRawMax = 10000;

struct Config {
  uint32_t sample_period_ns = 50000;    // T_x
  int32_t cmd_miss_limit = 3;           // N_miss exchanges in a row without a command -> gates off, trip
  uint32_t hb_timeout_samples = 1000;   // trip when (n - last controller heartbeat) exceeds it (50 ms)
  uint32_t hb_period_samples = 200;     // board heartbeat period (10 ms)
  uint32_t fault_repeat_samples = 2000; // BOARD_FAULT repeated while latched (100 ms)
  float trip_current_a = 30.0f;         // I_trip, |i| above it trips within the sample
  float dc_overvoltage_v = 250.0f;
  float dc_undervoltage_v = 150.0f;     // gates never enabled below it (not latched)
};

// A decoded command (controller -> board) in the protocol's representation.
struct Command {
  uint32_t sample = 0;       // the measurement sample it answers, low `sample_bits` bits valid
  uint8_t sample_bits = 32;  // 32 (FD), 8 (classic), 16 (serial)
  RefMode mode = RefMode::kVoltage;
  int16_t ref_raw[3] = {0, 0, 0};
  bool gate_enable = false;
};

// What is applied over the sample.
struct Output {
  bool have_ref = false;               // a valid command was ever received (else nothing to apply)
  RefMode mode = RefMode::kVoltage;
  int16_t ref_raw[3] = {0, 0, 0};      // the reference in force (the newest valid command, held)
  int8_t clamp[3] = {0, 0, 0};         // +1 / -1: the leg is clamped to +-V_dc/2 instead, 0: ref_raw applies
  bool gates_enabled = false;
  float duty[3] = {0.5f, 0.5f, 0.5f};  // PWM duty in [0, 1] of each leg for a real board (0.5 = midpoint)
};

struct Heartbeat {
  State state = State::kInit;
  uint32_t uptime_ms = 0;  // board time
  uint8_t rx_errors = 0;   // rejected frames, saturating at 255
};

struct FaultReport {
  Fault code = Fault::kNone;
  uint16_t status = 0;
  uint32_t sample = 0;
};

struct Counters {
  uint64_t commands_ok = 0;
  uint64_t commands_late = 0;      // valid frame, but for another sample (or a second one)
  uint64_t frames_rejected = 0;    // decoder rejections reported by the transport
  uint64_t missed = 0;             // samples without a valid command
  uint64_t trips = 0;
  uint64_t saturated = 0;          // samples with a clamped leg
};

// The missed-command watchdog on the sample counter: the command answering measurement k is due
// before sample k is applied; N_miss samples in a row without one: expired.
class CommandWatchdog {
 public:
  constexpr explicit CommandWatchdog(int32_t miss_limit = 3) noexcept
      : limit_(miss_limit < 1 ? 1u : static_cast<uint64_t>(miss_limit)) {}
  // Start counting at `first_sample` (as if the sample before it had been answered).
  void Arm(uint64_t first_sample) noexcept {
    next_due_ = first_sample;
    armed_ = true;
  }
  // A valid command answered `sample` (it arms the watchdog).
  void OnCommand(uint64_t sample) noexcept {
    next_due_ = sample + 1;
    armed_ = true;
  }
  // Samples up to and including k that no command answered since the last one (0: not armed).
  uint64_t Misses(uint64_t k) const noexcept { return armed_ && k + 1 > next_due_ ? k + 1 - next_due_ : 0; }
  bool Expired(uint64_t k) const noexcept { return Misses(k) >= limit_; }
  bool armed() const noexcept { return armed_; }
  uint64_t limit() const noexcept { return limit_; }

 private:
  uint64_t limit_;
  uint64_t next_due_ = 0;
  bool armed_ = false;
};

class BoardCore {
 public:
  constexpr explicit BoardCore(const Config& cfg = Config{}) noexcept : cfg_(cfg), watchdog_(cfg.cmd_miss_limit) {}

  // The ADC values of sample n (inverter currents, A; total dc-link voltage, V): the hardware
  // trips are evaluated on them. Returns the status word sent with measurement n.
  uint16_t BeginSample(uint64_t sample, const float i_inv_a[3], float v_dc_v) noexcept;
  // After BeginSample: true (and *out filled) when the board heartbeat is due with this measurement.
  bool HeartbeatDue(Heartbeat* out) noexcept;
  // A new trip, or the periodic repeat while latched: true once per report.
  bool TakeFaultReport(FaultReport* out) noexcept;

  // A valid command (decoded, CRC / counter checked). Returns true when it is this sample's command.
  bool OnCommand(const Command& c) noexcept;
  void OnControllerHeartbeat() noexcept {
    last_hb_sample_ = sample_;
    hb_seen_ = true;
  }
  void OnRejectedFrame() noexcept {
    ++counters_.frames_rejected;
    rejected_this_sample_ = true;
  }
  // The sample's decisions: reference in force, clamps, gates (and the PWM duty of a real board).
  const Output& EndSample() noexcept;

  // The gates could be enabled now if a fresh reference asked for it (no trip latched, armed,
  // dc link above undervoltage): for a caller that runs the split's inner loop (split_loop.hpp).
  bool gates_allowed() const noexcept { return !latched_ && armed_ && v_dc_v_ >= cfg_.dc_undervoltage_v; }
  State state() const noexcept;
  uint16_t status() const noexcept { return status_; }
  bool latched() const noexcept { return latched_; }
  bool has_command() const noexcept { return have_cmd_; }
  const Command& command() const noexcept { return cmd_; }  // this sample's (meaningful while has_command())
  const Output& output() const noexcept { return out_; }
  uint64_t sample() const noexcept { return sample_; }
  uint8_t rx_errors() const noexcept {
    return static_cast<uint8_t>(counters_.frames_rejected > 255 ? 255 : counters_.frames_rejected);
  }
  const Counters& counters() const noexcept { return counters_; }
  const Config& config() const noexcept { return cfg_; }

 private:
  void Trip(Fault code, uint16_t bits) noexcept;
  void Rearm() noexcept;
  void ApplyReference() noexcept;

  Config cfg_;
  CommandWatchdog watchdog_;  // armed at the first sample
  uint64_t sample_ = 0;
  uint64_t last_hb_sample_ = 0;      // heartbeat timeout measured from start-up until the first one
  uint64_t next_hb_tx_sample_ = 0;
  uint64_t next_fault_repeat_ = 0;
  float v_dc_v_ = 0.0f;
  uint16_t status_ = 0;
  uint16_t trip_bits_ = 0;
  bool hb_seen_ = false;
  bool latched_ = false;
  bool armed_ = true;                // false after a trip until GATE_ENABLE 0 -> 1
  bool saw_disable_ = false;
  bool have_cmd_ = false;            // a valid command for the present sample
  bool rejected_this_sample_ = false;
  bool missed_last_ = false;
  bool fault_pending_ = false;
  bool last_gate_enable_ = false;   // GATE_ENABLE of the reference in force
  Command cmd_{};
  Output out_{};
  FaultReport fault_{};
  Counters counters_{};
};

}  // namespace svoc::board::core
