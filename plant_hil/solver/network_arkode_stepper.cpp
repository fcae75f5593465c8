#include "plant_hil/solver/network_arkode_stepper.hpp"

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace svoc::plant {

namespace {
constexpr double kMaxRealStep = 2.5;  // h * R / L limit for a load (RK4: 2.785 on the real axis)

// RK4 amplification factor R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24.
double Rk4Gain(std::complex<double> z) {
  return std::abs(1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0))));
}
}  // namespace

NetworkArkodeStepper::NetworkArkodeStepper(const NetworkParams& p, const GridEmulator& grid,
                                           double internal_step_s)
    : NetworkStepper(p, grid),
      erk_(model_.layout().states(), internal_step_s, p.ts_s, &NetworkArkodeStepper::Rhs, this,
           "NetworkArkodeStepper") {
  CheckStability(internal_step_s);
}

void NetworkArkodeStepper::CheckStability(double h) const {
  NetworkModel m = model_;
  for (PoleState pole : {PoleState::kClosed, PoleState::kOpen}) {
    for (int ph = 0; ph < kPhases; ++ph) {
      m.set_breaker(ph, pole);
      PhaseSystem s;
      m.BuildPhaseSystem(ph, 0U, &s);
      std::array<int, kMaxSlots> slot{};
      const int n = m.ActiveSlots(ph, &slot);
      Eigen::MatrixXd a(n, n);
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) a(i, j) = s.a(slot[i], slot[j]);
      }
      const Eigen::VectorXcd lambda = Eigen::EigenSolver<Eigen::MatrixXd>(a, false).eigenvalues();
      for (const std::complex<double>& l : lambda) {
        if (Rk4Gain(h * l) <= 1.0 + 1e-9) continue;
        std::ostringstream os;
        os << "NetworkArkodeStepper: internal step " << h << " s is too long for the network's mode "
           << l << " 1/s (" << std::abs(l) / (2.0 * 3.141592653589793) << " Hz, phase " << ph
           << ", breaker " << (pole == PoleState::kClosed ? "closed" : "open")
           << "): RK4 is unstable there; shorten arkode_step_s or use the exact solver";
        throw std::invalid_argument(os.str());
      }
    }
  }
}

bool NetworkArkodeStepper::Integrable(const LoadParams& l) const noexcept {
  return erk_.h_s() * l.r_ohm <= kMaxRealStep * l.l_h;
}

int NetworkArkodeStepper::Rhs(double t, const double* x, double* dx, void* self_v) noexcept {
  auto* self = static_cast<NetworkArkodeStepper*>(self_v);
  const NetworkLayout& lay = self->model_.layout();
  for (int ph = 0; ph < kPhases; ++ph) {
    const int o = lay.Index(ph, 0);
    self->model_.PhaseDerivative(ph, x + o, self->drive_now_, self->grid_->Voltage(ph, t), dx + o);
  }
  return 0;
}

StepStatus NetworkArkodeStepper::Advance(const NetworkDrive& d, double t0, double t1,
                                         NetworkState* x1) noexcept {
  drive_now_ = d;
  last_flag_ = erk_.Evolve(t0, t1, x_.data(), x1->data());
  return last_flag_ < 0 ? StepStatus::kSolverError : StepStatus::kOk;
}

}  // namespace svoc::plant
