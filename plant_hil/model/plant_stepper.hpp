// Common interface of the plant integrators (ExactPlantStepper in model/, ArkodePlantStepper in
// solver/). A stepper owns the state x and the plant time t = t0 + sample*Ts; it reads the grid
// source e(t) from a GridEmulator it does not own (which must outlive it).
//
// Step(): advance one macro step Ts from t_k to t_k+1 with the inputs held (ZOH) over the step:
//   1. leg drive from (inputs, x(t_k)) by ResolveLegDrive (clamp, diode modes),
//   2. integrate x' = f(x, u, e(t)) over [t_k, t_k+1],
//   3. diode commutation (ApplyDiodeCommutation).
// On any status other than kOk the state, time and counter are unchanged.
// Real-time safety: Step() and Reset() are noexcept and do not allocate.
#pragma once

#include <cstdint>

#include "plant_hil/model/grid_emulator.hpp"
#include "plant_hil/model/plant_model.hpp"

namespace svoc::plant {

class PlantStepper {
 public:
  virtual ~PlantStepper() = default;
  PlantStepper(const PlantStepper&) = delete;
  PlantStepper& operator=(const PlantStepper&) = delete;

  virtual StepStatus Step(const PlantInputs& in) noexcept = 0;
  // Sets x(t0) = x0, sample counter 0. Leg drive reported as "driven, 0 V" until the first step.
  virtual void Reset(const StateVector& x0, double t0_s = 0.0) noexcept {
    x_ = x0;
    t0_s_ = t0_s;
    sample_ = 0;
    drive_ = LegDrive{};
  }
  virtual const char* name() const noexcept = 0;

  const StateVector& state() const noexcept { return x_; }
  double t_s() const noexcept { return t0_s_ + static_cast<double>(sample_) * model_.params().ts_s; }
  std::uint64_t sample() const noexcept { return sample_; }
  const LegDrive& last_drive() const noexcept { return drive_; }
  const PlantModel& model() const noexcept { return model_; }
  const GridEmulator& grid() const noexcept { return *grid_; }

 protected:
  PlantStepper(const PlantParams& p, const GridEmulator& grid)
      : model_(p), grid_(&grid), x_(StateVector::Zero()) {}
  double TimeOf(std::uint64_t k) const noexcept {
    return t0_s_ + static_cast<double>(k) * model_.params().ts_s;
  }
  static bool Finite(const PlantInputs& in) noexcept;

  PlantModel model_;
  const GridEmulator* grid_;
  StateVector x_;
  double t0_s_ = 0.0;
  std::uint64_t sample_ = 0;
  LegDrive drive_{};
};

}  // namespace svoc::plant
