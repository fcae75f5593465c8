# svoc-sim: the offline simulator (controller + plant in one process, lock-step).
add_executable(svoc-sim svoc_sim_main.cpp)
target_link_libraries(svoc-sim PRIVATE svoc_sim svoc_controller_config svoc_plant_config CLI11::CLI11)
target_compile_definitions(svoc-sim PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(svoc-sim)
