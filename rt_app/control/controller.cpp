#include "control/controller.hpp"

#include <algorithm>
#include <cmath>

namespace svoc::control {
namespace {

bool Finite(const ControllerInputs& in) noexcept {
  bool ok = std::isfinite(in.v_dc_v) && std::isfinite(in.t_s);
  for (int x = 0; x < 3; ++x) {
    ok = ok && std::isfinite(in.v_pcc_v[x]) && std::isfinite(in.i_inv_a[x]) && std::isfinite(in.v_grid_v[x]);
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
        n_f_band_(static_cast<std::uint32_t>(std::lround(p.protection.f_band_s / p.ts_s))) {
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
    f_out_count_ = 0;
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
    const bool out_of_order = have_last_ && in.sample <= last_sample_;
    if (out_of_order || !Finite(in)) {
      ++tel_.bad_input_samples;
      if (++consecutive_bad_ >= p_.protection.max_bad_samples) {
        Trip(TripCause::kStaleMeasurements, -1, double(consecutive_bad_), double(p_.protection.max_bad_samples), in.sample);
        tel_.trip.reached = true;  // max_bad_samples in a row trip: 3 of 3, not "3 > 2"
        SafeOutputs(out);
      } else if (out_of_order) {
        *out = last_out_;
      } else {
        SafeOutputs(out);
      }
      return;
    }
    if (have_last_ && in.sample > last_sample_ + 1) {  // saturating: a sender's jump must not wrap the count
      const std::uint64_t gap = in.sample - last_sample_ - 1;
      tel_.lost_samples = gap > UINT64_MAX - tel_.lost_samples ? UINT64_MAX : tel_.lost_samples + gap;
    }
    consecutive_bad_ = 0;
    last_sample_ = in.sample;
    have_last_ = true;
    if (CheckInstantaneous(in)) {
      SafeOutputs(out);
      return;
    }
    const double omega = tel_.mode == ControllerMode::kRunning ? Omega() : omega_n_;
    for (int x = 0; x < 3; ++x) {
      zv_[x] = qsg_v_[x].Step(in.v_pcc_v[x], omega);
      zi_[x] = qsg_i_[x].Step(in.i_inv_a[x], omega);
      zg_[x] = qsg_g_[x].Step(in.v_grid_v[x], omega);
      const Complex s = 0.5 * zv_[x] * std::conj(zi_[x]);
      tel_.p_w[x] = s.real();
      tel_.q_var[x] = s.imag();
      tel_.v_pcc_rms_v[x] = std::abs(zv_[x]) / kSqrt2;
      tel_.i_inv_rms_a[x] = std::abs(zi_[x]) / kSqrt2;
    }
    if (tel_.mode == ControllerMode::kSynchronising) {
      if (++samples_ < n_sync_) {
        SafeOutputs(out);
        return;
      }
      // Start on the PCC's positive-sequence phasor at nominal amplitude.
      const Sequences s = SymmetricalComponents(zv_);
      const double m = std::abs(s.pos);
      Start(m > 1e-3 ? kSqrt2 * p_.v_n_rms * s.pos / m : Complex{kSqrt2 * p_.v_n_rms, 0.0});
      ramp_.ResetApplied({});
      tel_.mode = ControllerMode::kRunning;
    }
    if (CheckSlow(in.sample)) {
      SafeOutputs(out);
      return;
    }
    ramp_.Step();
    tel_.setpoint_applied = ramp_.applied();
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

 protected:
  virtual double Omega() const noexcept = 0;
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
    if (in.v_dc_v < pr.vdc_min_v) {
      Trip(TripCause::kDcUndervoltage, -1, in.v_dc_v, pr.vdc_min_v, in.sample);
      return true;
    }
    if (in.v_dc_v > pr.vdc_max_v) {
      Trip(TripCause::kDcOvervoltage, -1, in.v_dc_v, pr.vdc_max_v, in.sample);
      return true;
    }
    return false;
  }

  // PCC over-voltage and loss of synchronism, on the QSG amplitudes and the S-VOC frequency.
  bool CheckSlow(std::uint64_t sample) noexcept {
    const ProtectionParams& pr = p_.protection;
    const double v_max = pr.v_pcc_max_pu * kSqrt2 * p_.v_n_rms;
    for (int x = 0; x < 3; ++x) {
      const double amp = std::abs(zv_[x]);
      pcc_ov_count_[x] = amp > v_max ? pcc_ov_count_[x] + 1 : 0;
      if (pcc_ov_count_[x] > n_pcc_ov_) {
        Trip(TripCause::kPccOvervoltage, x, amp, v_max, sample);
        return true;
      }
    }
    // Grid frequency from the positive sequence of the measured grid voltage (low-pass 20 ms); only
    // while that voltage is above 0.2 pu (a dead grid has no phase to follow).
    const Complex zg_pos = SymmetricalComponents(zg_).pos;
    const bool grid_present = std::abs(zg_pos) > 0.2 * kSqrt2 * p_.v_n_rms;
    if (grid_present && std::abs(zg_pos_prev_) > 0.0) {
      const double f_inst = std::arg(zg_pos * std::conj(zg_pos_prev_)) / (2.0 * kPi * p_.ts_s);
      f_grid_hz_ += (p_.ts_s / 0.02) * (f_inst - f_grid_hz_);
    }
    zg_pos_prev_ = grid_present ? zg_pos : Complex{};
    tel_.f_grid_hz = f_grid_hz_;
    // Out of band: the oscillator far from nominal, or (pole slipping) far from the grid.
    const double f_osc = Omega() / (2.0 * kPi);
    const double df_n = std::abs(f_osc - p_.f_n_hz);
    const double df_g = grid_present ? std::abs(f_grid_hz_ - f_osc) : 0.0;
    f_out_count_ = (df_n > pr.f_band_hz || df_g > pr.f_band_hz) ? f_out_count_ + 1 : 0;
    if (f_out_count_ > n_f_band_) {
      const bool vs_grid = df_g >= df_n;
      const double edge = vs_grid ? f_osc + std::copysign(pr.f_band_hz, f_grid_hz_ - f_osc)
                                  : p_.f_n_hz + std::copysign(pr.f_band_hz, f_osc - p_.f_n_hz);
      Trip(TripCause::kLossOfSync, -1, vs_grid ? f_grid_hz_ : f_osc, edge, sample);
      return true;
    }
    return false;
  }

  ControllerParams p_;
  double omega_n_;
  std::array<Qsg, 3> qsg_v_{}, qsg_i_{}, qsg_g_{};
  AbcZ zv_{}, zi_{}, zg_{};
  Complex zg_pos_prev_{};
  double f_grid_hz_ = 0.0;
  SetpointRamp ramp_;
  std::uint64_t n_sync_, samples_ = 0;
  std::uint32_t n_pcc_ov_, n_f_band_;
  std::array<std::uint32_t, 3> pcc_ov_count_{0, 0, 0};
  std::uint32_t f_out_count_ = 0;
  bool have_last_ = false;
  std::uint64_t last_sample_ = 0;
  int consecutive_bad_ = 0;
  ControllerOutputs last_out_{};
  Telemetry tel_{};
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
        detector_(p.fault, p.v_n_rms, p.ts_s) {
    for (auto& r : reg_) r = VoltageRegulator(p.loop, p.ts_s);
    Reset();
  }
  ControllerKind kind() const noexcept override {
    return estimator_ ? ControllerKind::kSvoc : ControllerKind::kSvocNoEstimator;
  }

 protected:
  double Omega() const noexcept override { return ref_.omega(); }
  void Start(Complex w_pos) noexcept override {
    ref_.Reset(w_pos);
    for (auto& r : reg_) r.Reset();
  }
  void ResetControl() noexcept override {
    ref_.Reset(Complex{kSqrt2 * p_.v_n_rms, 0.0});
    for (auto& r : reg_) r.Reset();
    detector_.Reset();
  }

  void Control(const ControllerInputs& in, Abc* i_ref) noexcept override {
    // Fault detector on the PCC amplitudes, then the estimator for the S-VOC feedback only.
    const std::array<double, 3> amp{std::abs(zv_[0]), std::abs(zv_[1]), std::abs(zv_[2])};
    const std::array<bool, 3>& faulty = detector_.Step(amp);
    tel_.faulty = faulty;
    EstimatedFeedback fb{zi_, EstimatorMode::kOff};
    if (estimator_) fb = EstimateFeedback(zi_, faulty);
    tel_.estimator = fb.mode;

    // References for this sample (from the oscillator state), then advance the oscillators.
    const AbcZ v_ref = ref_.v_ref();
    const PowerSetpoint& sp = ramp_.applied();
    ref_.Step(fb.i, sp.p_w, sp.q_var);
    tel_.v_ref = v_ref;
    tel_.v_seq = ref_.v_seq();
    tel_.i_fb_seq = ref_.feedback();

    const double w = ref_.omega();
    for (int x = 0; x < 3; ++x) {
      const double vm = std::abs(v_ref[x]);
      const Complex u = UnitReference(v_ref[x]);                 // (24)
      const Complex e_dq = Complex{vm, 0.0} - ToSync(zv_[x], u);  // (23), (25)
      const Complex i_ff{0.0, w * p_.loop.c_ff_f * vm};
      const double e_inst = v_ref[x].real() - in.v_pcc_v[x];
      const Complex e_fast = ToSync(Complex{e_inst, v_ref[x].imag() - zv_[x].imag()}, u);
      const VoltageRegulator::Result r = reg_[x].Step(e_dq, i_ff, e_fast);
      (*i_ref)[x] = CurrentReference(r, reg_[x].kp(), e_inst, u, reg_[x].i_max_pk());
      tel_.i_ref_dq_pk_a[x] = std::abs(r.i_tot_dq);
      tel_.limiting[x] = r.limiting;
    }
  }

 private:
  bool estimator_;
  SvocReference ref_;
  FaultDetector detector_;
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
      : ControllerBase(p), osc_(p.osc, p.v_n_rms, 2.0 * kPi * p.f_n_hz, p.ts_s), reg_(p.loop, p.ts_s) {
    Reset();
  }
  ControllerKind kind() const noexcept override { return ControllerKind::kBaseline; }

 protected:
  double Omega() const noexcept override { return osc_.omega(); }
  void Start(Complex w_pos) noexcept override {
    osc_.Reset(w_pos);
    reg_.Reset();
  }
  void ResetControl() noexcept override {
    osc_.Reset(Complex{kSqrt2 * p_.v_n_rms, 0.0});
    reg_.Reset();
  }

  void Control(const ControllerInputs& in, Abc* i_ref) noexcept override {
    const Complex w = osc_.state();
    const PowerSetpoint& sp = ramp_.applied();
    double p_tot = 0.0, q_tot = 0.0;
    for (int x = 0; x < 3; ++x) {
      p_tot += sp.p_w[x];
      q_tot += sp.q_var[x];
    }
    // i*_alpha-beta = 2/3 (P - jQ) v / |v|^2 for the three-phase setpoint.
    const Complex i_ref_ab = (2.0 / 3.0) * Complex{p_tot, -q_tot} * w / std::max(std::norm(w), 1e-6);
    const Complex i_ab = Clarke(in.i_inv_a);
    osc_.Step(i_ab - i_ref_ab);

    const double vm = std::abs(w);
    const Complex u = UnitReference(w);
    const Complex e_dq = Complex{vm, 0.0} - ToSync(Clarke(in.v_pcc_v), u);
    const Complex i_ff{0.0, osc_.omega() * p_.loop.c_ff_f * vm};
    const VoltageRegulator::Result r = reg_.Step(e_dq, i_ff);
    const Abc v_ref = InverseClarke(w);
    const Abc i_slow = InverseClarke(FromSync(r.i_slow_dq, u));
    for (int x = 0; x < 3; ++x) {
      const double i = r.scale * (reg_.kp() * (v_ref[x] - in.v_pcc_v[x]) + i_slow[x]);
      (*i_ref)[x] = std::clamp(i, -reg_.i_max_pk(), reg_.i_max_pk());
      tel_.v_ref[x] = w * PosSeqRotation(x);
      tel_.i_ref_dq_pk_a[x] = std::abs(r.i_tot_dq);
      tel_.limiting[x] = r.limiting;
    }
    tel_.v_seq = {w, {}, {}};
    tel_.i_fb_seq = {i_ab - i_ref_ab, {}, {}};
  }

 private:
  HopfOscillator osc_;
  VoltageRegulator reg_;
};

}  // namespace

bool ParseControllerKind(std::string_view name, ControllerKind* out) noexcept {
  if (name == "svoc") *out = ControllerKind::kSvoc;
  else if (name == "svoc-noest") *out = ControllerKind::kSvocNoEstimator;
  else if (name == "baseline") *out = ControllerKind::kBaseline;
  else return false;
  return true;
}

const char* ControllerKindName(ControllerKind k) noexcept {
  switch (k) {
    case ControllerKind::kSvoc: return "svoc";
    case ControllerKind::kSvocNoEstimator: return "svoc-noest";
    case ControllerKind::kBaseline: return "baseline";
  }
  return "?";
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
