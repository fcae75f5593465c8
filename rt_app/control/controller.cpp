#include "rt_app/control/controller.hpp"

#include "rt_app/common/names.hpp"
#include "rt_app/control/island.hpp"
#include "rt_app/control/moving_rms.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace svoc::control {
namespace {

bool Finite(const ControllerInputs& in) noexcept {
  bool ok = std::isfinite(in.v_dc_v) && std::isfinite(in.t_s);
  for (int x = 0; x < 3; ++x) {
    ok = ok && std::isfinite(in.v_pcc_v[x]) && std::isfinite(in.i_inv_a[x]) && std::isfinite(in.v_grid_v[x]);
  }
  return ok;
}

bool FinitePhasors(const PhasorInputs& in) noexcept {
  bool ok = std::isfinite(in.v_dc_v) && std::isfinite(in.t_s);
  for (int x = 0; x < 3; ++x) {
    ok = ok && std::isfinite(in.v_pcc[x].real()) && std::isfinite(in.v_pcc[x].imag()) &&
         std::isfinite(in.i_inv[x].real()) && std::isfinite(in.i_inv[x].imag()) &&
         std::isfinite(in.v_grid[x].real()) && std::isfinite(in.v_grid[x].imag());
  }
  return ok;
}

// What every controller shares: measurement QSGs and P/Q, the setpoint ramp, synchronisation,
// the current loops and the modulator.
class ControllerBase : public Controller {
 public:
  explicit ControllerBase(const ControllerParams& p)
      : p_(p),
        omega_n_(2.0 * kPi * p.f_n_hz),
        ramp_(p.ramp_w_per_s, p.ts_s),
        n_sync_(static_cast<std::uint64_t>(std::lround(p.sync_s / p.ts_s))),
        n_pcc_ov_(static_cast<std::uint32_t>(std::lround(p.protection.v_pcc_max_s / p.ts_s))),
        n_f_range_(static_cast<std::uint32_t>(std::lround(p.protection.f_range_s / p.ts_s))),
        slip_leak_(p.ts_s / p.protection.slip_leak_s) {
    const double retune = 2.0 * kPi * p.qsg.retune_hz;
    for (int x = 0; x < 3; ++x) {
      qsg_v_[x] = Qsg(p.qsg.k, p.qsg.k_dc, p.ts_s, omega_n_, retune);
      qsg_i_[x] = Qsg(p.qsg.k, p.qsg.k_dc, p.ts_s, omega_n_, retune);
      qsg_g_[x] = Qsg(p.qsg.k, p.qsg.k_dc, p.ts_s, omega_n_, retune);
    }
  }

  SetpointCheck SetSetpoint(const PowerSetpoint& sp) noexcept override {
    const SetpointCheck c = ValidateSetpoint(sp, p_.s_rated_va);
    if (c.ok()) {
      ramp_.SetTarget(sp);
      tel_.setpoint_target = sp;
    } else {
      ++tel_.rejected_setpoints;
    }
    return c;
  }
  const Telemetry& telemetry() const noexcept override { return tel_; }

  bool ResetTrip() noexcept override {
    if (!tel_.trip.tripped()) return false;
    tel_.trip = {};
    Reset();
    return true;
  }

  void TripExternal(const TripInfo& t) noexcept override {
    if (tel_.trip.tripped() || !t.tripped()) return;
    tel_.trip = t;
    tel_.mode = ControllerMode::kTripped;
  }

  void Reset() noexcept override {
    have_last_ = false;
    consecutive_bad_ = 0;
    pcc_ov_count_ = {0, 0, 0};
    f_range_count_ = 0;
    slip_rad_ = 0.0;
    rel_prev_ = {};
    for (int x = 0; x < 3; ++x) {
      qsg_v_[x].Reset();
      qsg_i_[x].Reset();
      qsg_g_[x].Reset();
    }
    zg_pos_prev_ = {};
    f_grid_hz_ = p_.f_n_hz;
    samples_ = 0;
    ramp_.ResetApplied({});
    tel_.mode = tel_.trip.tripped() ? ControllerMode::kTripped : ControllerMode::kSynchronising;
    ResetControl();
  }

  void Step(const ControllerInputs& in, ControllerOutputs* out) noexcept final {
    if (tel_.trip.tripped()) {
      SafeOutputs(out);
      return;
    }
    // Sample sequencing and finiteness: a repeated / out-of-order sample holds the last outputs, a
    // non-finite one gives the safe state; both count towards "stale measurements".
    const Admission adm = Admit(in.sample, Finite(in));
    if (adm != Admission::kStep) {
      if (adm == Admission::kHold) *out = last_out_;
      else SafeOutputs(out);
      return;
    }
    tel_.islanded = !in.grid_breaker_closed;
    if (CheckInstantaneous(in)) {
      SafeOutputs(out);
      return;
    }
    const double omega = tel_.mode == ControllerMode::kRunning ? Omega() : omega_n_;
    for (int x = 0; x < 3; ++x) {
      zv_[x] = qsg_v_[x].Step(in.v_pcc_v[x], omega);
      zi_[x] = qsg_i_[x].Step(in.i_inv_a[x], omega);
      zg_[x] = qsg_g_[x].Step(in.v_grid_v[x], omega);
      PhasorTelemetry(x);
    }
    if (!Prepare(in.sample)) {
      SafeOutputs(out);
      return;
    }
    Abc i_ref{};
    Control(in, &i_ref);
    const double half_dc = 0.5 * in.v_dc_v;
    for (int x = 0; x < 3; ++x) {
      tel_.i_ref_a[x] = i_ref[x];
      const double v = CurrentLoop(i_ref[x], in.i_inv_a[x], in.v_pcc_v[x], p_.loop.kp_i);
      out->modulation[x] = std::clamp(v / half_dc, -1.0, 1.0);
      out->v_inv_ref_v[x] = out->modulation[x] * half_dc;
    }
    out->gates_enabled = true;
    tel_.freq_hz = Omega() / (2.0 * kPi);
    last_out_ = *out;
  }

  // The split's host half: the same sequence as Step on the board's phasors (no QSG of its own, no
  // instantaneous path: the board runs it and its overcurrent trip), with Ts = the exchange period.
  bool StepPhasors(const PhasorInputs& in, PhasorOutputs* out) noexcept final {
    if (tel_.trip.tripped()) {
      SafePhasors(out);
      return true;
    }
    const Admission adm = Admit(in.sample, FinitePhasors(in));
    if (adm != Admission::kStep) {
      if (adm == Admission::kHold) *out = last_ph_;
      else SafePhasors(out);
      return true;
    }
    tel_.islanded = !in.grid_breaker_closed;
    if (CheckDc(in.v_dc_v, in.sample)) {
      SafePhasors(out);
      return true;
    }
    for (int x = 0; x < 3; ++x) {
      zv_[x] = in.v_pcc[x];
      zi_[x] = in.i_inv[x];
      zg_[x] = in.v_grid[x];
      PhasorTelemetry(x);
    }
    if (!Prepare(in.sample)) {
      SafePhasors(out);
      return true;
    }
    if (!ControlPhasors(out)) {
      SafePhasors(out);
      return false;
    }
    out->omega_rad_s = Omega();
    out->gates_enabled = true;
    out->island_integral = loops_islanded_;
    tel_.freq_hz = Omega() / (2.0 * kPi);
    last_ph_ = *out;
    return true;
  }

 protected:
  virtual double Omega() const noexcept = 0;
  // The positive-sequence oscillator's state (phase a, V peak, analytic).
  virtual Complex PositivePhasor() const noexcept = 0;
  virtual void Start(Complex w_pos) noexcept = 0;
  virtual void ResetControl() noexcept = 0;
  // Computes the instantaneous current references from the QSG outputs zv_, zi_.
  virtual void Control(const ControllerInputs& in, Abc* i_ref) noexcept = 0;

  void SafeOutputs(ControllerOutputs* out) noexcept {
    out->v_inv_ref_v = {0.0, 0.0, 0.0};
    out->modulation = {0.0, 0.0, 0.0};
    out->gates_enabled = false;
    last_out_ = *out;
  }

  void SafePhasors(PhasorOutputs* out) noexcept {
    *out = PhasorOutputs{};
    out->omega_rad_s = Omega();
    last_ph_ = *out;
  }

  // The host half's instantaneous part (split): none; a controller without a host half says so.
  virtual bool ControlPhasors(PhasorOutputs* out) noexcept {
    (void)out;
    return false;
  }

  enum class Admission : std::uint8_t { kStep, kHold, kSafe };
  // Sequencing and finiteness of sample `sample` (repeated / out of order: hold; non-finite: safe;
  // max_bad_samples of either in a row trip), the count of lost samples.
  Admission Admit(std::uint64_t sample, bool finite) noexcept {
    const bool out_of_order = have_last_ && sample <= last_sample_;
    if (out_of_order || !finite) {
      ++tel_.bad_input_samples;
      if (++consecutive_bad_ >= p_.protection.max_bad_samples) {
        Trip(TripCause::kStaleMeasurements, -1, double(consecutive_bad_), double(p_.protection.max_bad_samples), sample);
        tel_.trip.reached = true;  // max_bad_samples in a row trip: 3 of 3, not "3 > 2"
        return Admission::kSafe;
      }
      return out_of_order ? Admission::kHold : Admission::kSafe;
    }
    if (have_last_ && sample > last_sample_ + 1) {  // saturating: a sender's jump must not wrap the count
      const std::uint64_t gap = sample - last_sample_ - 1;
      tel_.lost_samples = gap > UINT64_MAX - tel_.lost_samples ? UINT64_MAX : tel_.lost_samples + gap;
    }
    consecutive_bad_ = 0;
    last_sample_ = sample;
    have_last_ = true;
    return Admission::kStep;
  }

  // Per-phase P, Q and amplitudes from the phasors zv_, zi_.
  void PhasorTelemetry(int x) noexcept {
    const Complex s = 0.5 * zv_[x] * std::conj(zi_[x]);
    tel_.p_w[x] = s.real();
    tel_.q_var[x] = s.imag();
    tel_.v_pcc_rms_v[x] = Mag(zv_[x]) / kSqrt2;
    tel_.i_inv_rms_a[x] = Mag(zi_[x]) / kSqrt2;
  }

  // With this sample's phasors in zv_, zi_, zg_: synchronisation (start on the PCC's positive
  // sequence), the slow protection, the setpoint ramp. False: the outputs are the safe state.
  bool Prepare(std::uint64_t sample) noexcept {
    if (tel_.mode == ControllerMode::kSynchronising) {
      if (++samples_ < n_sync_) return false;
      // Start on the PCC's positive-sequence phasor at nominal amplitude.
      const Sequences s = SymmetricalComponents(zv_);
      const double m = std::abs(s.pos);
      Start(m > 1e-3 ? kSqrt2 * p_.v_n_rms * s.pos / m : Complex{kSqrt2 * p_.v_n_rms, 0.0});
      ramp_.ResetApplied({});
      tel_.mode = ControllerMode::kRunning;
    }
    if (CheckSlow(sample)) return false;
    ramp_.Step();
    tel_.setpoint_applied = ramp_.applied();
    return true;
  }

  void Trip(TripCause c, int phase, double value, double limit, std::uint64_t sample) noexcept {
    tel_.trip = {c, phase, value, limit, sample};
    tel_.mode = ControllerMode::kTripped;
  }

  // Overcurrent and dc link, on the raw sample. True if tripped.
  bool CheckInstantaneous(const ControllerInputs& in) noexcept {
    const ProtectionParams& pr = p_.protection;
    for (int x = 0; x < 3; ++x) {
      if (std::abs(in.i_inv_a[x]) > pr.oc_trip_a) {
        Trip(TripCause::kOvercurrent, x, std::abs(in.i_inv_a[x]), pr.oc_trip_a, in.sample);
        return true;
      }
    }
    return CheckDc(in.v_dc_v, in.sample);
  }

  bool CheckDc(double v_dc_v, std::uint64_t sample) noexcept {
    const ProtectionParams& pr = p_.protection;
    if (v_dc_v < pr.vdc_min_v) {
      Trip(TripCause::kDcUndervoltage, -1, v_dc_v, pr.vdc_min_v, sample);
      return true;
    }
    if (v_dc_v > pr.vdc_max_v) {
      Trip(TripCause::kDcOvervoltage, -1, v_dc_v, pr.vdc_max_v, sample);
      return true;
    }
    return false;
  }

  // PCC over-voltage, then the frequency protection, on the QSG amplitudes and the S-VOC frequency.
  bool CheckSlow(std::uint64_t sample) noexcept {
    const ProtectionParams& pr = p_.protection;
    const double v_max = pr.v_pcc_max_pu * kSqrt2 * p_.v_n_rms;
    for (int x = 0; x < 3; ++x) {
      const double amp = Mag(zv_[x]);
      pcc_ov_count_[x] = amp > v_max ? pcc_ov_count_[x] + 1 : 0;
      if (pcc_ov_count_[x] > n_pcc_ov_) {
        Trip(TripCause::kPccOvervoltage, x, amp, v_max, sample);
        return true;
      }
    }
    // Grid frequency from the positive sequence of the measured grid voltage (low-pass 20 ms); only
    // while that voltage is above 0.2 pu (a dead grid has no phase to follow).
    const Complex zg_pos = SymmetricalComponents(zg_).pos;
    const bool grid_present = Mag(zg_pos) > 0.2 * kSqrt2 * p_.v_n_rms;
    if (grid_present && Norm2(zg_pos_prev_) > 0.0) {
      const double f_inst = std::arg(zg_pos * std::conj(zg_pos_prev_)) / (2.0 * kPi * p_.ts_s);
      f_grid_hz_ += (p_.ts_s / 0.02) * (f_inst - f_grid_hz_);
    }
    zg_pos_prev_ = grid_present ? zg_pos : Complex{};
    grid_present_ = grid_present;
    tel_.f_grid_hz = f_grid_hz_;
    return CheckFrequency(grid_present, zg_pos, sample);
  }

  // Frequency protection: the oscillator outside [f_min, f_max] for f_range_s (under- / over-frequency),
  // or slipping poles against the measured grid: the angle between the oscillator's positive-sequence
  // phasor and the grid's, unwrapped and integrated with a leak of slip_leak_s, reaching slip_cycles
  // full turns. A synchronised oscillator stays within a fraction of a turn of the grid (phase jumps
  // included), so a frequency inside the range that the oscillator follows trips neither; a sustained
  // frequency difference above slip_cycles / slip_leak_s does, whatever the oscillator's own frequency.
  bool CheckFrequency(bool grid_present, Complex zg_pos, std::uint64_t sample) noexcept {
    const ProtectionParams& pr = p_.protection;
    const double f_osc = Omega() / (2.0 * kPi);
    const bool below = f_osc < pr.f_min_hz;
    f_range_count_ = (below || f_osc > pr.f_max_hz) ? f_range_count_ + 1 : 0;
    if (f_range_count_ > n_f_range_) {
      Trip(TripCause::kFrequencyOutOfRange, -1, f_osc, below ? pr.f_min_hz : pr.f_max_hz, sample);
      return true;
    }
    // Islanded (the breaker is open) there is no synchronism with the grid to lose: no slip is
    // counted, and it starts from zero at the reconnection (docs/CONTROL_DESIGN.md section 12).
    const bool connected = grid_present && !tel_.islanded;
    const Complex rel = PositivePhasor() * std::conj(zg_pos);
    if (connected && Norm2(rel_prev_) > 0.0) {
      slip_rad_ += std::arg(rel * std::conj(rel_prev_)) - slip_rad_ * slip_leak_;
    }
    if (tel_.islanded) slip_rad_ = 0.0;
    rel_prev_ = connected ? rel : Complex{};
    tel_.slip_cycles = slip_rad_ / (2.0 * kPi);
    if (std::abs(tel_.slip_cycles) > pr.slip_cycles) {
      Trip(TripCause::kLossOfSync, -1, std::abs(tel_.slip_cycles), pr.slip_cycles, sample);
      return true;
    }
    return false;
  }

  // The voltage loops' integral action (both controllers, section 12): the island's from the opening
  // until the reconnection's fade-in has finished (island_loops), else the configured one; the
  // regulators' gains change only when that does. `regs`: the S-VOC's three, the baseline's one.
  void UseIslandIntegral(bool island_loops, std::span<VoltageRegulator> regs) noexcept {
    if (island_loops == loops_islanded_) return;
    loops_islanded_ = island_loops;
    for (VoltageRegulator& r : regs) {
      if (loops_islanded_) r.SetIntegral(p_.island.ki_v, p_.island.ki_v_rotation_deg);
      else r.SetIntegral(p_.loop.ki_v, p_.loop.ki_v_rotation_deg);
    }
  }
  // Back to the configured integral action (a reset, a start).
  void UseConfiguredIntegral(std::span<VoltageRegulator> regs) noexcept {
    for (VoltageRegulator& r : regs) r.SetIntegral(p_.loop.ki_v, p_.loop.ki_v_rotation_deg);
    loops_islanded_ = false;
  }

  ControllerParams p_;
  double omega_n_;
  std::array<Qsg, 3> qsg_v_{}, qsg_i_{}, qsg_g_{};
  AbcZ zv_{}, zi_{}, zg_{};
  Complex zg_pos_prev_{};
  double f_grid_hz_ = 0.0;
  bool grid_present_ = false;  // the measured grid(-side) voltage is above 0.2 pu
  SetpointRamp ramp_;
  std::uint64_t n_sync_, samples_ = 0;
  std::uint32_t n_pcc_ov_, n_f_range_;
  double slip_leak_;
  double slip_rad_ = 0.0;
  Complex rel_prev_{};
  std::array<std::uint32_t, 3> pcc_ov_count_{0, 0, 0};
  std::uint32_t f_range_count_ = 0;
  bool have_last_ = false;
  std::uint64_t last_sample_ = 0;
  int consecutive_bad_ = 0;
  ControllerOutputs last_out_{};
  PhasorOutputs last_ph_{};
  Telemetry tel_{};
  bool loops_islanded_ = false;  // the voltage loops run the island's integral action
};

// ---------------------------------------------------------------------------------------------
// S-VOC (Fig. 2): per-phase references from three oscillators, per-phase nested loops, fault
// detector + feedback estimator.
class SvocController final : public ControllerBase {
 public:
  SvocController(const ControllerParams& p, bool estimator)
      : ControllerBase(p),
        estimator_(estimator),
        ref_(p.osc, p.v_n_rms, 2.0 * kPi * p.f_n_hz, p.ts_s),
        detector_(p.fault, p.v_n_rms, kSqrt2 * p.s_rated_va / (3.0 * p.v_n_rms), p.ts_s),
        freq_(p.freq, p.osc.k_v * p.osc.k_i / p.osc.c_f, p.v_n_rms, p.f_n_hz, p.s_rated_va / 3.0,
              p.protection.f_min_hz, p.protection.f_max_hz, p.ts_s),
        qtrack_(p.qtrack, p.v_n_rms, p.s_rated_va / 3.0, p.ts_s),
        island_(p.island, p.freq.droop_pct / 100.0 * 2.0 * kPi * p.f_n_hz / (p.s_rated_va / 3.0), p.s_rated_va / 3.0,
                p.ramp_w_per_s, p.ts_s),
        fade_(p.island.q_trim_fade_s, p.ts_s),
        y_grid_(p.freq.x_grid_ohm > 0.0 ? Complex{0.0, -1.0 / p.freq.x_grid_ohm} : Complex{}),
        v_min_pk_(p.freq.v_min_pu * kSqrt2 * p.v_n_rms),
        ldc_(p.island, p.loop.c_ff_f, p.v_n_rms, p.ts_s) {
    for (auto& r : reg_) r = VoltageRegulator(p.loop, p.ts_s);
    Reset();
  }
  ControllerKind kind() const noexcept override {
    return estimator_ ? ControllerKind::kSvoc : ControllerKind::kSvocNoEstimator;
  }
  void SetResync(bool on) noexcept override { resync_ = on; }

 protected:
  double Omega() const noexcept override { return ref_.omega(); }
  Complex PositivePhasor() const noexcept override { return ref_.positive().state(); }
  void Start(Complex w_pos) noexcept override {
    ref_.Reset(w_pos);
    ResetBlocks();
  }
  void ResetControl() noexcept override {
    ref_.Reset(Complex{kSqrt2 * p_.v_n_rms, 0.0});
    ResetBlocks();
    detector_.Reset();
  }

  void Control(const ControllerInputs& in, Abc* i_ref) noexcept override {
    const AbcZ v_ref = References();
    VoltageLoops(in, v_ref, i_ref);
  }

  // The split's host half: the references and the slow part of the voltage loops (section 13.2).
  bool ControlPhasors(PhasorOutputs* out) noexcept override {
    const AbcZ v_ref = References();
    const double w = ref_.omega();
    for (int x = 0; x < 3; ++x) {
      const double vm = Mag(v_ref[x]);
      const Complex u = UnitReference(v_ref[x]);
      const Complex e_dq = Complex{vm, 0.0} - ToSync(zv_[x], u);
      const Complex i_ff{0.0, w * p_.loop.c_ff_f * vm};
      const VoltageRegulator::Result r = reg_[x].Step(e_dq, i_ff);
      out->v_ref[x] = v_ref[x];
      out->a[x] = r.scale * FromSync(r.i_slow_dq, u);
      out->scale[x] = r.scale;
      tel_.i_ref_a[x] = r.scale * reg_[x].kp() * (v_ref[x].real() - zv_[x].real()) + out->a[x].real();
      tel_.i_ref_dq_pk_a[x] = Mag(r.i_tot_dq);
      tel_.limiting[x] = r.limiting;
    }
    return true;
  }

  // The sample's voltage references v*_x (analytic): setpoints, fault detector, Q trim, island
  // impedances, feedback and estimator, then the oscillators and the centre frequency advance.
  AbcZ References() noexcept {
    // Setpoints for eq. (17): P*_eff (droop, rating) and Q*, divided by the Q-tracking trim so that i*
    // delivers them at the trimmed reference.
    const PowerSetpoint sp = IslandSetpoint(ramp_.applied());
    const Abc p_eff = freq_.EffectiveP(sp);
    Abc p_osc{}, q_osc{};
    for (int x = 0; x < 3; ++x) {
      p_osc[x] = p_eff[x] / (1.0 + fade_.Trim(qtrack_.trim())[x]);
      q_osc[x] = sp.q_var[x] / (1.0 + fade_.Trim(qtrack_.trim())[x]);
    }
    // Fault detector on the PCC amplitudes and the deviations from the setpoint currents.
    const AbcZ i_set = ref_.ReferenceCurrents(p_osc, q_osc);
    const Abc amp{Mag(zv_[0]), Mag(zv_[1]), Mag(zv_[2])};
    const Abc dev{Mag(zi_[0] - i_set[0]), Mag(zi_[1] - i_set[1]), Mag(zi_[2] - i_set[2])};
    const std::array<bool, 3>& faulty = detector_.Step(amp, dev);
    tel_.faulty = faulty;
    // Islanded, Q is the island's load, not a setpoint to track: the trim holds and fades out of the
    // reference (and back in after the reconnection), so that the island's amplitudes are the droops'
    // alone and the inverters do not circulate Q through different trims (section 12).
    fade_.Step(tel_.islanded);
    const Abc trim = fade_.Trim(tel_.islanded ? qtrack_.trim() : qtrack_.Step(amp, tel_.q_var, sp.q_var, faulty, tel_.limiting));
    AbcZ v_ref = ref_.v_ref();
    for (int x = 0; x < 3; ++x) v_ref[x] *= 1.0 + trim[x];
    // Islanded: a virtual inductance in series with the reference, faded in with the trim's fade-out
    // (section 12): it decouples paralleled inverters on short lines. And the line-drop compensation
    // (section 12): the reference is raised by the drop of the feeder (ldc_r_ohm + j w ldc_l_h) at
    // the branch's output current (i_inv less its filter capacitor's j w C v_pcc), so that the droops
    // act at the bus every inverter shares, whatever its feeder: Q shared by rating.
    const double w_isl = 1.0 - fade_.weight();
    if (w_isl > 0.0) IslandImpedances(w_isl, &v_ref);
    else ldc_.Reset();

    // Feedback into the S-VOC: synchronising feedback while the PCC is strong enough to sync to, then
    // the estimator (eqs. 28-32) for the faulty phases.
    const bool strong = Mag(SymmetricalComponents(zv_).pos) >= v_min_pk_;
    // Islanded, and until the island's virtual inductance has faded out after a reconnection, no
    // synchronising feedback: its model current X_grid^-1 (v* - v_pcc) would read the virtual drop.
    const bool sync_fb = strong && ((!tel_.islanded && fade_.weight() == 1.0) || p_.island.sync_feedback);
    const AbcZ i_fb = sync_fb ? SynchronisingFeedback(zi_, v_ref, zv_, y_grid_) : zi_;
    EstimatedFeedback fb{i_fb, EstimatorMode::kOff};
    if (estimator_) fb = EstimateFeedback(i_fb, faulty);
    tel_.estimator = fb.mode;

    // Advance the oscillators (v_ref holds this sample's references), then the centre frequency: held
    // when every phase is faulty, or when none is and the PCC is weak (a deep balanced fault).
    ref_.Step(fb.i, p_osc, q_osc);
    const bool hold = fb.mode == EstimatorMode::kAllFaulty || (fb.mode == EstimatorMode::kOff && !strong);
    freq_.Update(ref_.omega(), (p_osc[0] + p_osc[1] + p_osc[2]) / 3.0, hold);
    ref_.SetCentre(freq_.omega_c(), freq_.rotation());
    tel_.v_ref = v_ref;
    tel_.v_seq = ref_.v_seq();
    tel_.i_fb_seq = ref_.feedback();
    return v_ref;
  }

 private:
  void ResetBlocks() noexcept {
    freq_.Reset();
    ref_.SetCentre(freq_.omega_c(), freq_.rotation());
    qtrack_.Reset();
    island_.Reset();
    fade_.Reset();
    for (auto& r : reg_) r.Reset();
    UseConfiguredIntegral(reg_);
    ldc_.Reset();
  }

  // The island's impedances, weighted by its fade-in w (island.hpp TrimFade): v_ref -= w j w L_v i_inv
  // (virtual inductance), and v_ref scaled by the line-drop compensation (island.hpp), per phase.
  void IslandImpedances(double w, AbcZ* v_ref) noexcept {
    const double om = ref_.omega();
    const Complex z_v{0.0, w * om * p_.island.virtual_l_h};
    for (int x = 0; x < 3; ++x) (*v_ref)[x] -= z_v * zi_[x];
    if (!ldc_.on()) return;
    for (int x = 0; x < 3; ++x) (*v_ref)[x] *= ldc_.Step(x, w, om, zv_[x], zi_[x]);
  }

  // The applied setpoint plus the island's resynchronisation offset (island.hpp); on a change of the
  // breaker state the voltage loops take the island's (or back the configured) integral action.
  PowerSetpoint IslandSetpoint(const PowerSetpoint& applied) noexcept {
    // The island's loops from the opening until the trim has faded back in after the reconnection.
    UseIslandIntegral(tel_.islanded || fade_.weight() < 1.0, reg_);
    const Sequences g = SymmetricalComponents(zg_), v = SymmetricalComponents(zv_);
    const bool active = tel_.islanded && resync_ && grid_present_ && Norm2(v.pos) > 0.0;
    const double d_phi = active ? std::arg(g.pos * std::conj(v.pos)) : 0.0;
    const double d_omega = active ? 2.0 * kPi * f_grid_hz_ - Omega() : 0.0;
    const double off = island_.Step(tel_.islanded, active, d_omega, d_phi);
    tel_.resync_active = active;
    tel_.resync_offset_w = off;
    PowerSetpoint sp = applied;
    if (off != 0.0)
      for (double& p : sp.p_w) p += off;
    return sp;
  }

  // Per-phase nested loops (Fig. 5) in each phase's own frame, eqs. (23)-(27).
  void VoltageLoops(const ControllerInputs& in, const AbcZ& v_ref, Abc* i_ref) noexcept {
    const double w = ref_.omega();
    for (int x = 0; x < 3; ++x) {
      const double vm = Mag(v_ref[x]);
      const Complex u = UnitReference(v_ref[x]);                 // (24)
      const Complex e_dq = Complex{vm, 0.0} - ToSync(zv_[x], u);  // (23), (25)
      const Complex i_ff{0.0, w * p_.loop.c_ff_f * vm};
      const double e_inst = v_ref[x].real() - in.v_pcc_v[x];
      const Complex e_fast = ToSync(Complex{e_inst, v_ref[x].imag() - zv_[x].imag()}, u);
      const VoltageRegulator::Result r = reg_[x].Step(e_dq, i_ff, e_fast);
      (*i_ref)[x] = CurrentReference(r, reg_[x].kp(), e_inst, u, reg_[x].i_max_pk());
      tel_.i_ref_dq_pk_a[x] = Mag(r.i_tot_dq);
      tel_.limiting[x] = r.limiting;
    }
  }

  bool estimator_;
  SvocReference ref_;
  FaultDetector detector_;
  FrequencyControl freq_;
  QTracking qtrack_;
  IslandResync island_;
  TrimFade fade_;
  bool resync_ = false;
  Complex y_grid_;
  double v_min_pk_;
  LineDropCompensation ldc_;
  std::array<VoltageRegulator, 3> reg_{};
};

// ---------------------------------------------------------------------------------------------
// Baseline "existing VOC" (Fig. 1(b), Fig. 6): ONE positive-sequence Andronov-Hopf oscillator fed
// with the alpha-beta current error, nested loops in its synchronous (dq) frame with the same
// anti-windup limiter on the dq current vector, no estimator. The per-phase P part of the voltage
// loop and the current loop are the same as the S-VOC's, so the comparison isolates the reference
// generation and the feedback.
class BaselineController final : public ControllerBase {
 public:
  explicit BaselineController(const ControllerParams& p)
      : ControllerBase(p), osc_(p.osc, p.v_n_rms, 2.0 * kPi * p.f_n_hz, p.ts_s), reg_(p.loop, p.ts_s),
        i_max_rms_(p.loop.i_max_rms_a),
        // Its only P-f droop is the oscillator's own (sync_droop_pct): the resynchronisation acts through it.
        island_(p.island, p.osc.sync_droop_pct / 100.0 * 2.0 * kPi * p.f_n_hz / (p.s_rated_va / 3.0),
                p.s_rated_va / 3.0, p.ramp_w_per_s, p.ts_s),
        fade_(p.island.q_trim_fade_s, p.ts_s),
        ldc_(p.island, p.loop.c_ff_f, p.v_n_rms, p.ts_s) {
    const auto n = static_cast<std::size_t>(std::lround(1.0 / (p.f_n_hz * p.ts_s)));
    for (auto& r : rms_) r = MovingRms(n);
    Reset();
  }
  ControllerKind kind() const noexcept override { return ControllerKind::kBaseline; }
  void SetResync(bool on) noexcept override { resync_ = on; }

 protected:
  double Omega() const noexcept override { return osc_.omega(); }
  Complex PositivePhasor() const noexcept override { return osc_.state(); }
  void Start(Complex w_pos) noexcept override {
    osc_.Reset(w_pos);
    reg_.Reset();
    for (auto& r : rms_) r.Reset();
    ResetIsland();
  }
  void ResetControl() noexcept override {
    osc_.Reset(Complex{kSqrt2 * p_.v_n_rms, 0.0});
    reg_.Reset();
    ResetIsland();
  }

  void Control(const ControllerInputs& in, Abc* i_ref) noexcept override {
    const Complex w_osc = osc_.state();
    const PowerSetpoint& sp = ramp_.applied();
    double p_tot = 0.0, q_tot = 0.0;
    for (int x = 0; x < 3; ++x) {
      p_tot += sp.p_w[x];
      q_tot += sp.q_var[x];
    }
    // The island blocks of the S-VOC (section 12), on the one positive-sequence oscillator: the island's
    // integral action, the resynchronisation offset on P*, the virtual inductance and the line-drop
    // compensation on the reference (w below), all inactive while grid-connected (w == w_osc).
    const double off = IslandStep();
    if (off != 0.0) p_tot += 3.0 * off;
    const Complex w = IslandReference(w_osc);
    // i*_alpha-beta = 2/3 (P - jQ) v / |v|^2 for the three-phase setpoint.
    const Complex i_ref_ab = (2.0 / 3.0) * Complex{p_tot, -q_tot} * w_osc / std::max(Norm2(w_osc), 1e-6);
    const Complex i_ab = Clarke(in.i_inv_a);
    osc_.Step(i_ab - i_ref_ab);

    // One regulator in the oscillator's dq frame; its output limited PER PHASE (Fig. 7: the faulty
    // phase's current is bounded), the integrator held back by the positive-sequence part of what
    // the three limiters took away.
    const double vm = Mag(w);
    const Complex u = UnitReference(w);
    const Complex e_dq = Complex{vm, 0.0} - ToSync(Clarke(in.v_pcc_v), u);
    const Complex i_ff{0.0, osc_.omega() * p_.loop.c_ff_f * vm};
    const Complex tot_dq = reg_.Total(e_dq, i_ff);
    const Complex slow_ab = FromSync(tot_dq - reg_.kp() * e_dq, u);
    // Per phase: the total from the QSG (analytic) and with the instantaneous measurement (what the
    // proportional path sees); one scale for all three, set by the phase closest to its limit.
    std::array<Complex, 3> tot{};
    Abc tot_fast{};
    double s = 1.0;
    for (int x = 0; x < 3; ++x) {
      const Complex rot = PosSeqRotation(x);
      const Complex v_ref = w * rot;                        // v*_x, analytic
      const Complex slow = slow_ab * rot;                   // X + ff in phase x
      tot[x] = reg_.kp() * (v_ref - zv_[x]) + slow;
      tot_fast[x] = reg_.kp() * (v_ref.real() - in.v_pcc_v[x]) + slow.real();
      const double rms = rms_[x].Step(tot_fast[x]);
      s = std::min(s, std::min(reg_.LimitScale(Mag(tot[x])), rms > i_max_rms_ ? i_max_rms_ / rms : 1.0));
      tel_.v_ref[x] = v_ref;
    }
    Complex cut_pos{};
    for (int x = 0; x < 3; ++x) {
      (*i_ref)[x] = std::clamp(s * tot_fast[x], -reg_.i_max_pk(), reg_.i_max_pk());
      cut_pos += (s - 1.0) * tot[x] * std::conj(PosSeqRotation(x)) / 3.0;
      tel_.i_ref_dq_pk_a[x] = s * Mag(tot[x]);
      tel_.limiting[x] = s < 1.0;
    }
    reg_.Integrate(e_dq, tot_dq, tot_dq + ToSync(cut_pos, u));
    tel_.v_seq = {w, {}, {}};
    tel_.i_fb_seq = {i_ab - i_ref_ab, {}, {}};
  }

 private:
  void ResetIsland() noexcept {
    island_.Reset();
    fade_.Reset();
    ldc_.Reset();
    UseConfiguredIntegral({&reg_, 1});
  }

  // The island's weight, integral action and resynchronisation offset (W per phase), as the S-VOC's.
  double IslandStep() noexcept {
    fade_.Step(tel_.islanded);
    UseIslandIntegral(tel_.islanded || fade_.weight() < 1.0, {&reg_, 1});
    // The positive sequences only where the resynchronisation uses them (islanded, asked to, a grid).
    bool active = false;
    double d_phi = 0.0;
    if (tel_.islanded && resync_ && grid_present_) {
      const Complex v = SymmetricalComponents(zv_).pos;
      active = Norm2(v) > 0.0;
      if (active) d_phi = std::arg(SymmetricalComponents(zg_).pos * std::conj(v));
    }
    const double d_omega = active ? 2.0 * kPi * f_grid_hz_ - Omega() : 0.0;
    const double off = island_.Step(tel_.islanded, active, d_omega, d_phi);
    tel_.resync_active = active;
    tel_.resync_offset_w = off;
    return off;
  }

  // The reference the voltage loop regulates: the oscillator's, less the virtual inductance's drop at
  // the positive-sequence current, scaled by the line-drop compensation; the oscillator's own while
  // connected.
  Complex IslandReference(Complex w_osc) noexcept {
    const double wi = 1.0 - fade_.weight();
    if (wi <= 0.0) {
      ldc_.Reset();
      return w_osc;
    }
    const double om = osc_.omega();
    const Complex i_pos = SymmetricalComponents(zi_).pos;
    Complex w = w_osc - Complex{0.0, wi * om * p_.island.virtual_l_h} * i_pos;
    if (ldc_.on()) w *= ldc_.Step(0, wi, om, SymmetricalComponents(zv_).pos, i_pos);
    return w;
  }

  HopfOscillator osc_;
  VoltageRegulator reg_;
  std::array<MovingRms, 3> rms_{};
  double i_max_rms_ = 0.0;
  IslandResync island_;
  TrimFade fade_;  // the island's weight (the baseline has no Q* trim to fade)
  LineDropCompensation ldc_;
  bool resync_ = false;
};

}  // namespace

static_assert(names::kControllers.size() == 3 && static_cast<int>(ControllerKind::kBaseline) == 2,
              "common/names.hpp kControllers lists every ControllerKind in its order");

bool ParseControllerKind(std::string_view name, ControllerKind* out) noexcept {
  const int k = names::IndexOf(names::kControllers, name);
  if (k < 0) return false;
  *out = static_cast<ControllerKind>(k);
  return true;
}

const char* ControllerKindName(ControllerKind k) noexcept {
  return names::NameOf(names::kControllers, static_cast<int>(k));
}

std::unique_ptr<Controller> MakeController(ControllerKind kind, const ControllerParams& p) {
  switch (kind) {
    case ControllerKind::kSvoc: return std::make_unique<SvocController>(p, true);
    case ControllerKind::kSvocNoEstimator: return std::make_unique<SvocController>(p, false);
    case ControllerKind::kBaseline: return std::make_unique<BaselineController>(p);
  }
  return nullptr;
}

}  // namespace svoc::control
