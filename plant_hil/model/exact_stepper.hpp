// Exact discretisation of the linear plant over one macro step Ts (reference and fast solver):
//   x+ = Ad x + Bd0 u_k + G0 e_k + G1 (e_k+1 - e_k)
// u: zero-order hold (the inverter leg voltage is held over the step, exact);
// e: first-order hold between e(t_k) and e(t_k+1) (exact for a linearly varying source; for the
//    50 Hz sinusoid the interpolation error is <= (omega*Ts)^2/8 = 3e-5 of the amplitude).
// Matrices per phase (the 12x12 system is block diagonal, so this is the exact 12-state result),
// from exp([[A, bu, be, 0], [0, 0, 0, 0], [0, 0, 0, 1/Ts], [0, 0, 0, 0]] * Ts) (Eigen
// MatrixExponential, computed at construction) for the conducting leg and for the blocked leg.
// Construction: not real-time safe (may throw std::invalid_argument on bad params).
#pragma once

#include <array>

#include "plant_hil/model/plant_stepper.hpp"

namespace svoc::plant {

class ExactPlantStepper final : public PlantStepper {
 public:
  ExactPlantStepper(const PlantParams& p, const GridEmulator& grid);
  StepStatus Step(const PlantInputs& in) noexcept override;
  const char* name() const noexcept override { return "exact"; }

  struct PhaseDiscrete {
    PhaseMatrix ad;
    PhaseVector bd0;  // ZOH column for u
    PhaseVector g0;   // e_k column
    PhaseVector g1;   // (e_k+1 - e_k) column (FOH)
  };
  // [phase][0 = leg conducting/driven, 1 = leg blocked]
  const PhaseDiscrete& discrete(int phase, bool blocked) const noexcept {
    return d_[phase][blocked ? 1 : 0];
  }

 private:
  std::array<std::array<PhaseDiscrete, 2>, kPhases> d_{};
};

}  // namespace svoc::plant
