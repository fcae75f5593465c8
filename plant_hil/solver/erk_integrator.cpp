#include "plant_hil/solver/erk_integrator.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace svoc::plant {

struct ErkIntegrator::Impl {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  void* mem = nullptr;

  ~Impl() {
    if (mem != nullptr) ERKStepFree(&mem);
    if (y != nullptr) N_VDestroy(y);
    if (ctx != nullptr) SUNContext_Free(&ctx);
  }
};

namespace {
void Check(int flag, const char* owner, const char* what) {
  if (flag < 0) {
    throw std::runtime_error(std::string(owner) + ": " + what + " failed, flag " + std::to_string(flag));
  }
}

// Silences SUNDIALS' stderr printing; failures are reported through return codes.
void QuietErrors(int, const char*, const char*, char*, void*) {}

// Classic 4-stage, 4th-order Runge-Kutta (no embedding: fixed step, no error control). One stage
// fewer than ARKODE's default order-4 table (Zonneveld 5-3-4) for the same order.
void SetRk4Table(void* mem, const char* owner) {
  const realtype c[4] = {0.0, 0.5, 0.5, 1.0};
  const realtype a[16] = {0.0, 0.0, 0.0, 0.0,  //
                          0.5, 0.0, 0.0, 0.0,  //
                          0.0, 0.5, 0.0, 0.0,  //
                          0.0, 0.0, 1.0, 0.0};
  const realtype b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
  ARKodeButcherTable table = ARKodeButcherTable_Create(4, 4, 0, const_cast<realtype*>(c),
                                                       const_cast<realtype*>(a),
                                                       const_cast<realtype*>(b), nullptr);
  if (table == nullptr) throw std::runtime_error(std::string(owner) + ": Butcher table failed");
  const int flag = ERKStepSetTable(mem, table);  // copies the table
  ARKodeButcherTable_Free(table);
  Check(flag, owner, "ERKStepSetTable");
}
}  // namespace

int ErkIntegrator::Callback(double t, void* y, void* ydot, void* self_v) noexcept {
  auto* self = static_cast<ErkIntegrator*>(self_v);
  return self->rhs_(t, N_VGetArrayPointer(static_cast<N_Vector>(y)),
                    N_VGetArrayPointer(static_cast<N_Vector>(ydot)), self->user_);
}

ErkIntegrator::ErkIntegrator(int n, double h_s, double ts_s, Rhs rhs, void* user, const char* owner)
    : n_(n), h_s_(h_s), ts_s_(ts_s), rhs_(rhs), user_(user), impl_(new Impl) {
  try {
    const double steps = ts_s / h_s;
    if (!(std::isfinite(h_s) && h_s > 0.0 && h_s <= ts_s) ||
        std::abs(steps - std::round(steps)) > 1e-6 * steps) {
      throw std::invalid_argument(std::string(owner) + ": internal step must divide Ts");
    }
    Check(SUNContext_Create(nullptr, &impl_->ctx), owner, "SUNContext_Create");
    impl_->y = N_VNew_Serial(n, impl_->ctx);
    if (impl_->y == nullptr) throw std::runtime_error(std::string(owner) + ": N_VNew_Serial failed");
    N_VConst(0.0, impl_->y);
    impl_->mem = ERKStepCreate(
        [](realtype t, N_Vector y, N_Vector ydot, void* ud) -> int { return Callback(t, y, ydot, ud); },
        0.0, impl_->y, impl_->ctx);
    if (impl_->mem == nullptr) throw std::runtime_error(std::string(owner) + ": ERKStepCreate failed");
    Check(ERKStepSetErrHandlerFn(impl_->mem, QuietErrors, nullptr), owner, "ERKStepSetErrHandlerFn");
    Check(ERKStepSetUserData(impl_->mem, this), owner, "ERKStepSetUserData");
    SetRk4Table(impl_->mem, owner);
    Check(ERKStepSetFixedStep(impl_->mem, h_s_), owner, "ERKStepSetFixedStep");
    Check(ERKStepSStolerances(impl_->mem, 1e-8, 1e-10), owner, "ERKStepSStolerances");  // unused
    Check(ERKStepSetMaxNumSteps(impl_->mem, static_cast<long>(std::round(steps)) + 10), owner,
          "ERKStepSetMaxNumSteps");
    const std::vector<double> zero(static_cast<std::size_t>(n), 0.0);
    std::vector<double> out(static_cast<std::size_t>(n));
    const int flag = Evolve(0.0, ts_s_, zero.data(), out.data());
    if (flag < 0) {
      throw std::runtime_error(std::string(owner) + ": warm-up step failed, flag " + std::to_string(flag));
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

ErkIntegrator::~ErkIntegrator() { delete impl_; }

long ErkIntegrator::rhs_evals() const noexcept {
  long n = 0;
  if (ERKStepGetNumRhsEvals(impl_->mem, &n) < 0) return -1;
  return n;
}

int ErkIntegrator::Evolve(double t0, double t1, const double* x0, double* x1) noexcept {
  double* y = N_VGetArrayPointer(impl_->y);
  for (int i = 0; i < n_; ++i) y[i] = x0[i];
  int flag = ERKStepReset(impl_->mem, t0, impl_->y);
  if (flag < 0) return flag;
  flag = ERKStepSetStopTime(impl_->mem, t1);
  if (flag < 0) return flag;
  realtype tret = t0;
  flag = ERKStepEvolve(impl_->mem, t1, impl_->y, &tret, ARK_NORMAL);
  if (flag < 0) return flag;
  if (std::abs(tret - t1) > 1e-9 * ts_s_) return -1000;  // did not reach the step boundary
  for (int i = 0; i < n_; ++i) x1[i] = y[i];
  return flag;
}

}  // namespace svoc::plant
