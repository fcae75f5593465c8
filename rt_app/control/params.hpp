// Every controller parameter, with its unit. Values live in config/svoc.toml (the one parameter
// table, with the reason for each value); rt_app/config/controller_config.hpp loads and checks them.
#pragma once

namespace svoc::control {

struct OscillatorParams {
  double xi = 0.0;        // xi: amplitude-restoring gain of the Andronov-Hopf oscillator, 1/(V^2 s)
  double k_v = 0.0;       // k_v: oscillator-to-inverter voltage scaling, V/V
  double k_i = 0.0;       // k_i: inverter-to-oscillator current scaling, A/A
  double c_f = 0.0;       // C: virtual capacitance of the oscillator, F
};

struct QsgParams {
  double k = 0.0;         // SOGI damping gain, 1 (sets the quadrature generator's bandwidth)
  double k_dc = 0.0;      // dc-estimator gain, 1 (removes dc offsets from both outputs)
  double retune_hz = 0.0; // retune the discretisation when the frequency moves by more than this, Hz
};

struct LoopParams {
  double kp_v = 0.0;              // voltage loop proportional gain (instantaneous error), A/V
  double ki_v = 0.0;              // voltage loop integral gain (synchronous frame), A/(V s)
  double ki_v_rotation_deg = 0.0; // rotation of the integral action, deg (see nested_loop.hpp)
  double k_aw = 0.0;              // back-calculation anti-windup gain, 1/s
  double c_ff_f = 0.0;            // capacitor-current feed-forward capacitance, F
  double kp_i = 0.0;              // current loop proportional gain, V/A (ohm)
  double i_max_rms_a = 0.0;       // current limit per phase, A rms (Table I: 10 A)
};

struct FaultDetectorParams {
  double detect_pu = 0.0;   // phase is faulty when its PCC amplitude falls below this, pu
  double release_pu = 0.0;  // and healthy again once above this (hysteresis), pu
  double detect_s = 0.0;    // below detect_pu for this long before flagging, s
  double release_s = 0.0;   // above release_pu for this long before releasing, s
};

struct ProtectionParams {
  double oc_trip_a = 0.0;       // instantaneous overcurrent trip per phase, A (peak)
  double vdc_min_v = 0.0;       // dc-link undervoltage trip, V (total)
  double vdc_max_v = 0.0;       // dc-link overvoltage trip, V (total)
  double v_pcc_max_pu = 0.0;    // PCC over-voltage trip level, pu of sqrt2*Vn (QSG amplitude)
  double v_pcc_max_s = 0.0;     // ... for this long, s
  double f_band_hz = 0.0;       // loss of synchronism: |f - f_n| above this, Hz
  double f_band_s = 0.0;        // ... for this long, s
  int max_bad_samples = 0;      // consecutive repeated / out-of-order / non-finite samples before a trip
};

struct ControllerParams {
  double v_n_rms = 0.0;      // Vn: nominal phase voltage, V rms (Table I: 50 V)
  double f_n_hz = 0.0;       // nominal frequency, Hz (Table I: 50 Hz)
  double ts_s = 0.0;         // Ts: controller sample time, s (Table II: 50 us)
  double s_rated_va = 0.0;   // S_rated: rated apparent power of the inverter (3 phases), VA
  double ramp_w_per_s = 0.0; // rate limit on each phase's applied P* and Q*, W/s (var/s)
  double sync_s = 0.0;       // pre-synchronisation time with gates off before enabling, s
  OscillatorParams osc;
  QsgParams qsg;
  LoopParams loop;
  FaultDetectorParams fault;
  ProtectionParams protection;
};

}  // namespace svoc::control
