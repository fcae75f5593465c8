// The measured quantities of one sample as the board's ADCs see them (docs/BOARD_PROTOCOL.md
// section 2): one definition, embedded (as the first base) where these fields repeat: the plant's
// measurement (plant::PlantMeasurements), the protocol's payload (board::MeasPayload) and the
// controller's front-end measurement (io::Measurement), so that a copy between them is one
// assignment, `to.values() = from.values()`, and a field added here reaches all of them.
#pragma once

#include <array>

namespace svoc::board {

struct SampleValues {
  std::array<double, 3> i_inv_a{};   // inverter (bridge-side inductor) current, + out of the inverter, A
  std::array<double, 3> v_pcc_v{};   // PCC / capacitor voltage to the dc midpoint, V
  std::array<double, 3> v_grid_v{};  // grid-emulator voltage, V
  double v_dc_v = 0.0;               // total dc-link voltage (both halves), V

  SampleValues& values() noexcept { return *this; }
  const SampleValues& values() const noexcept { return *this; }
};

}  // namespace svoc::board
