// Every controller parameter, with its unit. Values live in config/svoc.toml (the one parameter
// table, with the reason for each value); rt_app/config/controller_config.hpp loads and checks them.
#pragma once

namespace svoc::control {

// The configuration gives the droops (sync_droop_pct, q_v_droop_pct); xi and C follow from them
// (OscillatorFromDroops, oscillator.hpp).
struct OscillatorParams {
  double xi = 0.0;        // xi: amplitude-restoring gain of the Andronov-Hopf oscillator, 1/(V^2 s)
  double k_v = 0.0;       // k_v: oscillator-to-inverter voltage scaling, V/V
  double k_i = 0.0;       // k_i: inverter-to-oscillator current scaling, A/A
  double c_f = 0.0;       // C: virtual capacitance of the oscillator, F
  double sync_droop_pct = 0.0;  // intrinsic P-f droop of the oscillator, % of f_n per 100 % rating
  double q_v_droop_pct = 0.0;   // Q-V droop, % of Vn per 100 % of the per-phase rating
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
  double dev_on_pu = 0.0;   // abnormal when |i_inv - i*| exceeds the least-deviating phase's by this,
                            // pu of the rated current (peak)
  double dev_off_pu = 0.0;  // ... and normal again below this (hysteresis), pu
  double dev_ratio = 0.0;   // both thresholds are raised by dev_ratio times the least deviation, 1
};

struct FrequencyParams {       // frequency_control.hpp
  double droop_pct = 0.0;    // steady-state P-f droop: frequency change in % of f_n per 100 % of the
                             // per-phase rating, %
  double tau_c_s = 0.0;      // time constant of the centre-frequency follower, s
  double p_limit_pu = 0.0;   // the droop moves |P*_eff| at most to p_limit_pu * sqrt(S_phase^2 - Q*^2), pu
  double x_grid_ohm = 0.0;   // grid reactance assumed by the synchronising feedback and the follower's
                             // setpoint model, ohm (0: no synchronising feedback, no model)
  double v_min_pu = 0.0;     // synchronising feedback and follower only while |V_pcc,pos| >= this, pu
};

struct QTrackingParams {      // q_tracking.hpp
  double k_q = 0.0;          // integral gain of the reference-amplitude trim on (Q* - Q)/S_phase, 1/s
  double band_pu = 0.0;      // active only while | |V_pcc| - Vn | <= band_pu * Vn (held outside), pu
  double trim_max_pu = 0.0;  // |trim| <= trim_max_pu of the reference amplitude, pu
  double limit_hold_s = 0.0; // held while the phase's current limiter acts and for this long after, s
};

struct IslandParams {          // island.hpp
  double resync_tau_s = 0.2;    // frequency-matching time constant of the resynchronisation, s
  double resync_k_phase = 1.0;  // phase-matching gain of the resynchronisation, 1/s
  double resync_max_pu = 0.95;  // |offset| <= resync_max_pu * S_phase, pu
  double ki_v = 50.0;           // islanded: integral voltage gain, A/(V s)
  double ki_v_rotation_deg = 30.0; // islanded: rotation of the integral action, deg
  bool sync_feedback = false;   // islanded: keep the synchronising feedback (its grid reactance model)
  double q_trim_fade_s = 0.5;   // the Q* trim fades out of the reference over this after islanding, s
  double virtual_l_h = 2e-3;    // islanded: virtual inductance in series with the reference (faded in), H
                                // (per unit of the rating: ControllerForRating scales it by S_rated / rating)
  double ldc_r_ohm = 0.0;       // islanded: line-drop compensation, resistance of the feeder to the bus, ohm
  double ldc_l_h = 0.0;         // islanded: line-drop compensation, inductance of the feeder to the bus, H
  double ldc_tau_s = 0.1;       // islanded: low-pass time constant of the compensated drop, s
};

struct ProtectionParams {
  double oc_trip_a = 0.0;       // instantaneous overcurrent trip per phase, A (peak)
  double vdc_min_v = 0.0;       // dc-link undervoltage trip, V (total)
  double vdc_max_v = 0.0;       // dc-link overvoltage trip, V (total)
  double v_pcc_max_pu = 0.0;    // PCC over-voltage trip level, pu of sqrt2*Vn (QSG amplitude)
  double v_pcc_max_s = 0.0;     // ... for this long, s
  double f_min_hz = 0.0;        // under-frequency trip: the oscillator below this, Hz
  double f_max_hz = 0.0;        // over-frequency trip: the oscillator above this, Hz
  double f_range_s = 0.0;       // ... for this long, s
  double slip_cycles = 0.0;     // loss of synchronism: accumulated slip against the grid above this, turns
  double slip_leak_s = 0.0;     // leak time constant of the accumulated slip, s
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
  FrequencyParams freq;
  QTrackingParams qtrack;
  IslandParams island;
  ProtectionParams protection;
};

}  // namespace svoc::control
