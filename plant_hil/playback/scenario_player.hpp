// The plant side of a scenario's playback now lives with the plant: plant_hil/playback/scenario_plant.hpp
// (the controller side: sim/setpoint_player.hpp). This header only forwards there, for code that
// still includes it by this name.
#pragma once

#include "plant_hil/playback/scenario_plant.hpp"
