# The plant side of a scenario's playback (grid events, pre-roll, the scenario's load, the grid
# reference): the scenario model and the plant, no controller.
add_library(svoc_plant_playback STATIC scenario_plant.cpp)
target_link_libraries(svoc_plant_playback PUBLIC svoc_scenario svoc_plant_solver)
svoc_target_options(svoc_plant_playback)
