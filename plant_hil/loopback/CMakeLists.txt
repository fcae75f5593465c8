# Loopback front end: the exact virtual plant inside the front end (timing report, tests).
add_library(svoc_io_loopback STATIC loopback_frontend.cpp)
target_link_libraries(svoc_io_loopback PUBLIC svoc_plant_solver svoc_runtime)
svoc_target_options(svoc_io_loopback)
