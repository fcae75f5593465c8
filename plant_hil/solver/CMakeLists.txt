# Virtual plant integration: the ONLY code that includes SUNDIALS headers.
add_library(svoc_plant_solver STATIC
  erk_integrator.cpp
  arkode_stepper.cpp
  plant.cpp
  network_arkode_stepper.cpp
  microgrid.cpp)
target_link_libraries(svoc_plant_solver PUBLIC svoc_plant_model
                      PRIVATE SUNDIALS::arkode SUNDIALS::nvecserial)
svoc_target_options(svoc_plant_solver)
