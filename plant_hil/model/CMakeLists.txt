# Virtual plant equations: pure math (Eigen only; no SUNDIALS, no toml).
add_library(svoc_plant_model STATIC
  plant_model.cpp
  grid_emulator.cpp
  steady_state.cpp
  exact_stepper.cpp
  network_model.cpp
  network_stepper.cpp
  network_exact_stepper.cpp)
target_link_libraries(svoc_plant_model PUBLIC Eigen3::Eigen)
svoc_target_options(svoc_plant_model)

# [plant] table loader (start-up only): kept apart so svoc_plant_model has no toml dependency.
add_library(svoc_plant_config STATIC plant_config.cpp)
target_link_libraries(svoc_plant_config PUBLIC svoc_plant_model svoc_config)
svoc_target_options(svoc_plant_config)
