# The plant side of a scenario's playback (grid events, pre-roll, the scenario's load, the grid
# reference): the scenario model and the plant, no controller.
add_library(svoc_plant_playback STATIC scenario_plant.cpp)
target_link_libraries(svoc_plant_playback PUBLIC svoc_scenario svoc_plant_solver)
svoc_target_options(svoc_plant_playback)
# The plant side of a microgrid scenario: the N-branch plant's playback (load banks, breaker events),
# its synchronism-check relay and the one-cycle meters they use; no controller, so svoc-plant runs
# microgrid scenarios too, and svoc-sim runs the same playback in process.
add_library(svoc_microgrid_playback STATIC cycle_meter.cpp sync_check.cpp microgrid_player.cpp)
target_link_libraries(svoc_microgrid_playback PUBLIC svoc_config svoc_scenario svoc_plant_playback svoc_plant_solver
                      svoc_plant_config)
svoc_target_options(svoc_microgrid_playback)
