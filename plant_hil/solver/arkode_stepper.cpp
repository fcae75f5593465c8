#include "solver/arkode_stepper.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace svoc::plant {

struct ArkodePlantStepper::Impl {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  void* mem = nullptr;
  LegDrive drive{};  // leg drive of the step being integrated (read by the RHS)

  ~Impl() {
    if (mem != nullptr) ERKStepFree(&mem);
    if (y != nullptr) N_VDestroy(y);
    if (ctx != nullptr) SUNContext_Free(&ctx);
  }
};

namespace {
void Check(int flag, const char* what) {
  if (flag < 0) {
    throw std::runtime_error(std::string("ArkodePlantStepper: ") + what + " failed, flag " +
                             std::to_string(flag));
  }
}

// Silences SUNDIALS' stderr printing; failures are reported through return codes.
void QuietErrors(int, const char*, const char*, char*, void*) {}
}  // namespace

int ArkodePlantStepper::Rhs(double t, void* y, void* ydot, void* self_v) noexcept {
  auto* self = static_cast<ArkodePlantStepper*>(self_v);
  const double* x = N_VGetArrayPointer(static_cast<N_Vector>(y));
  double* dx = N_VGetArrayPointer(static_cast<N_Vector>(ydot));
  const LegDrive& d = self->impl_->drive;
  for (int ph = 0; ph < kPhases; ++ph) {
    const int o = kStatesPerPhase * ph;
    self->model_.PhaseDerivative(ph, x + o, d.u_v[ph], self->grid_->Voltage(ph, t),
                                 d.mode[ph] == LegMode::kBlocked, dx + o);
  }
  return 0;
}

ArkodePlantStepper::ArkodePlantStepper(const PlantParams& p, const GridEmulator& grid,
                                       double internal_step_s)
    : PlantStepper(p, grid), h_s_(internal_step_s), impl_(new Impl) {
  try {
    const double n = p.ts_s / h_s_;
    if (!(std::isfinite(h_s_) && h_s_ > 0.0 && h_s_ <= p.ts_s) ||
        std::abs(n - std::round(n)) > 1e-6 * n) {
      throw std::invalid_argument("ArkodePlantStepper: internal step must divide Ts");
    }
    Check(SUNContext_Create(nullptr, &impl_->ctx), "SUNContext_Create");
    impl_->y = N_VNew_Serial(kStates, impl_->ctx);
    if (impl_->y == nullptr) throw std::runtime_error("ArkodePlantStepper: N_VNew_Serial failed");
    N_VConst(0.0, impl_->y);
    impl_->mem = ERKStepCreate(
        [](realtype t, N_Vector y, N_Vector ydot, void* ud) -> int { return Rhs(t, y, ydot, ud); },
        0.0, impl_->y, impl_->ctx);
    if (impl_->mem == nullptr) throw std::runtime_error("ArkodePlantStepper: ERKStepCreate failed");
    Check(ERKStepSetErrHandlerFn(impl_->mem, QuietErrors, nullptr), "ERKStepSetErrHandlerFn");
    Check(ERKStepSetUserData(impl_->mem, this), "ERKStepSetUserData");
    // Classic 4-stage, 4th-order Runge-Kutta (no embedding: fixed step, no error control). One
    // stage fewer than ARKODE's default order-4 table (Zonneveld 5-3-4) for the same order.
    const realtype c[4] = {0.0, 0.5, 0.5, 1.0};
    const realtype a[16] = {0.0, 0.0, 0.0, 0.0,  //
                            0.5, 0.0, 0.0, 0.0,  //
                            0.0, 0.5, 0.0, 0.0,  //
                            0.0, 0.0, 1.0, 0.0};
    const realtype b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
    ARKodeButcherTable table =
        ARKodeButcherTable_Create(4, 4, 0, const_cast<realtype*>(c), const_cast<realtype*>(a),
                                  const_cast<realtype*>(b), nullptr);
    if (table == nullptr) throw std::runtime_error("ArkodePlantStepper: Butcher table failed");
    const int flag = ERKStepSetTable(impl_->mem, table);  // copies the table
    ARKodeButcherTable_Free(table);
    Check(flag, "ERKStepSetTable");
    Check(ERKStepSetFixedStep(impl_->mem, h_s_), "ERKStepSetFixedStep");
    Check(ERKStepSStolerances(impl_->mem, 1e-8, 1e-10), "ERKStepSStolerances");  // unused (fixed)
    Check(ERKStepSetMaxNumSteps(impl_->mem, static_cast<long>(std::round(n)) + 10),
          "ERKStepSetMaxNumSteps");
    // Warm-up: ARKODE allocates its work vectors (interpolation history etc.) lazily on the first
    // ERKStepEvolve; do that here so Step() never allocates. The state is reset afterwards.
    if (Step(PlantInputs{}) != StepStatus::kOk) {
      throw std::runtime_error("ArkodePlantStepper: warm-up step failed, flag " +
                               std::to_string(last_flag_));
    }
    PlantStepper::Reset(StateVector::Zero(), 0.0);
  } catch (...) {
    delete impl_;
    throw;
  }
}

ArkodePlantStepper::~ArkodePlantStepper() { delete impl_; }

long ArkodePlantStepper::rhs_evals() const noexcept {
  long n = 0;
  if (ERKStepGetNumRhsEvals(impl_->mem, &n) < 0) return -1;
  return n;
}

StepStatus ArkodePlantStepper::Step(const PlantInputs& in) noexcept {
  if (!Finite(in)) return StepStatus::kBadInput;
  const double t0 = TimeOf(sample_), t1 = TimeOf(sample_ + 1);
  impl_->drive = ResolveLegDrive(model_.params(), in, x_);
  double* y = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < kStates; ++i) y[i] = x_(i);

  last_flag_ = ERKStepReset(impl_->mem, t0, impl_->y);
  if (last_flag_ < 0) return StepStatus::kSolverError;
  last_flag_ = ERKStepSetStopTime(impl_->mem, t1);
  if (last_flag_ < 0) return StepStatus::kSolverError;
  realtype tret = t0;
  last_flag_ = ERKStepEvolve(impl_->mem, t1, impl_->y, &tret, ARK_NORMAL);
  if (last_flag_ < 0) return StepStatus::kSolverError;
  if (std::abs(tret - t1) > 1e-9 * model_.params().ts_s) {
    last_flag_ = -1000;  // did not reach the step boundary (not a SUNDIALS code)
    return StepStatus::kSolverError;
  }

  StateVector x1;
  for (int i = 0; i < kStates; ++i) x1(i) = y[i];
  ApplyDiodeCommutation(impl_->drive, &x1);
  if (!x1.allFinite()) return StepStatus::kNonFinite;
  x_ = x1;
  drive_ = impl_->drive;
  ++sample_;
  return StepStatus::kOk;
}

}  // namespace svoc::plant
