// svoc-plant for a microgrid scenario: the N-branch plant (sim::MicrogridScenarioPlant: its
// inverters, load banks, breaker events and synchronism-check relay, exactly as svoc-sim plays them)
// against N svoc-rt processes, inverter k on its own channels (io_drivers/lcm/lcm_channels.hpp:
// SVOC_MEAS_k / SVOC_CMD_k / SVOC_STATUS_RT_k; N = 1: the single-inverter names).
// N >= 2: inverter k's key (PlantNodeOptions::inverter_keys, else the bench key) checks its status and
// signs the plant's status to it (SVOC_STATUS_PLANT_k); before sample 0 every svoc-rt proves its key
// with a verified status, and one whose statuses fail it (app::kKeyMismatchStatuses) is refused at once,
// naming the inverter and the reason.
//
// Lock-step only: publish every inverter's measurement k; wait until every inverter has answered k
// (each one's missing measurement re-sent after retransmit_ms); one 50 us step of the network with
// all N commands; k += 1. Inverter k's measurement is its branch as its board would send it, with the
// grid-side voltage of the breaker as v_grid_v while the breaker is open, and the breaker's auxiliary
// contact and the relay's resync request in board_status (io::plant_status bits).
// The run stops (status failed, every inverter's gates off since nothing is stepped any more) when one
// svoc-rt announces the end of its run before the scenario's end, or stays silent for give_up_s; the
// message names that inverter and its channel (PlantSummary::DescribeStop).
// SVOC_GRID_EVENT: grid-emulator events as the single-inverter plant; breaker operations
// (grid_event_t.breaker: island = open, reconnect = close through the synchronism check) are applied
// at their sample and answered then on SVOC_GRID_EVENT_ACK (refused with the check's reading while
// |df|, |dphi| or |dV| is outside the scenario's [microgrid.sync_check] windows).
// NOT real-time safe as a whole (LCM publishes allocate), as the single-inverter node.
// The body is plant_hil/app/microgrid_node.cpp (library svoc_microgrid_plant_node); the microgrid
// playback it runs is plant_hil/playback/microgrid_player.hpp, shared with svoc-sim.
#pragma once

#include <atomic>

#include "plant_hil/model/plant_config.hpp"
#include "plant_hil/app/plant_node.hpp"
#include "rt_app/scenario/scenario.hpp"

namespace svoc::plant_app {

// Throws config::ConfigError for an impossible scenario or a wall-clock request.
PlantSummary RunMicrogridPlantNode(const sim::Scenario& sc, const plant::PlantConfig& pc, const PlantNodeOptions& o,
                                   const std::atomic<bool>* stop = nullptr, const std::atomic<int>* signal = nullptr);

}  // namespace svoc::plant_app
