// Exact discretisation of the N-branch network over one macro step Ts (reference and fast solver):
//   x+ = Ad x + sum_k Bd_k u_k + G0 e_k + G1 (e_k+1 - e_k)
// per phase (the phases are independent), over the slots active in the phase's present topology,
// from one augmented matrix exponential exp([[A, Bu, be, 0], [0, 0, 0, 0], [0, 0, 0, 1/Ts],
// [0, 0, 0, 0]] * Ts) (ZOH for the legs, first-order hold for e; exactness as in exact_stepper.hpp).
//
// Discretisations are cached per phase and per blocked-leg pattern (2^N patterns): the
// all-conducting one is computed when a phase's topology changes (breaker pole, load contactor or
// load value: once per change, inside the call that changes it or inside the Step() that ends with a
// pole opening at its current zero); a pattern with blocked legs is computed on its first use after
// a change. No step recomputes anything otherwise (discretisations() counts them). The matrices
// have a fixed maximum size: nothing is allocated after construction.
// With one branch and no line this is, operation for operation, ExactPlantStepper.
// Construction: not real-time safe (may throw std::invalid_argument on bad params).
#pragma once

#include <cstdint>
#include <vector>

#include "plant_hil/model/network_stepper.hpp"

namespace svoc::plant {

class NetworkExactStepper final : public NetworkStepper {
 public:
  NetworkExactStepper(const NetworkParams& p, const GridEmulator& grid);
  const char* name() const noexcept override { return "exact"; }

  struct PhaseDiscrete {
    bool valid = false;
    int n = 0;                         // active slots
    std::array<int, kMaxSlots> slot{}; // their slot indices in the phase block
    SlotMatrix ad;
    SlotInputMatrix bd;                // column k: ZOH column of leg k
    SlotVector g0, g1;
  };
  // Computed on demand (const view of the cache; for tests).
  const PhaseDiscrete& discrete(int phase, unsigned blocked_mask) noexcept;
  std::uint64_t discretisations() const noexcept { return discretisations_; }

 private:
  StepStatus Advance(const NetworkDrive& d, double t0, double t1, NetworkState* x1) noexcept override;
  void OnTopologyChanged(int phase) noexcept override;
  void Discretise(int phase, unsigned blocked_mask, PhaseDiscrete* out) noexcept;
  PhaseDiscrete& Entry(int phase, unsigned mask) noexcept {
    return cache_[static_cast<std::size_t>(phase) * patterns_ + mask];
  }

  std::size_t patterns_;
  std::vector<PhaseDiscrete> cache_;  // [phase][blocked mask], sized at construction
  std::uint64_t discretisations_ = 0;
};

}  // namespace svoc::plant
