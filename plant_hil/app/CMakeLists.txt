# svoc-plant: the virtual plant as an LCM process. The node is a library for in-process tests.
add_library(svoc_plant_node STATIC plant_node.cpp plant_buses.cpp command_guard.cpp)
target_link_libraries(svoc_plant_node PUBLIC svoc_scenario svoc_plant_playback svoc_plant_solver svoc_runtime svoc_lcm_types svoc_io_lcm svoc_security)
svoc_target_options(svoc_plant_node)
# svoc-plant's node for a microgrid scenario (microgrid_node.hpp): the microgrid playback on LCM.
add_library(svoc_microgrid_plant_node STATIC microgrid_node.cpp)
target_link_libraries(svoc_microgrid_plant_node PUBLIC svoc_plant_node svoc_microgrid_playback)
svoc_target_options(svoc_microgrid_plant_node)
add_executable(svoc-plant svoc_plant_main.cpp)
target_link_libraries(svoc-plant PRIVATE svoc_plant_node svoc_microgrid_plant_node svoc_param_table svoc_scenario_fit svoc_plant_config svoc_data_dir CLI11::CLI11)
svoc_target_options(svoc-plant)
