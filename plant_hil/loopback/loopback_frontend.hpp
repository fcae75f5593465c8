// Loopback front end: the virtual plant (exact discretisation, 0.1 us per step) inside the
// front end, so svoc-rt can run its wall-clock loop with the controller in the loop but no
// transport (timing report, zero-allocation test). Write() steps the plant with the command;
// Read() returns the plant's measurement once per step.
// Open()/Close()/constructor NOT real-time safe; Read/Write/WaitReadable/stats real-time safe
// (the exact stepper is allocation-free).
#pragma once

#include <memory>

#include "io_drivers/frontend.hpp"
#include "plant_hil/solver/plant.hpp"

namespace svoc::io {

class LoopbackFrontEnd final : public FrontEnd {
 public:
  LoopbackFrontEnd(const plant::PlantParams& pp, double ts_s);
  bool Open(std::string* error) override;
  void Close() override {}
  bool Read(Measurement* m) noexcept override;
  bool Write(const Command& c) noexcept override;
  bool WaitReadable(std::int64_t timeout_ns) noexcept override;
  const FrontEndStats& stats() const noexcept override { return stats_; }
  const char* name() const noexcept override { return "loopback"; }

 private:
  std::unique_ptr<plant::Plant> plant_;
  double ts_s_;
  std::uint64_t k_ = 0;
  bool fresh_ = true;
  FrontEndStats stats_{};
};

}  // namespace svoc::io
