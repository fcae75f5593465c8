# LCM front end (svoc-rt <-> svoc-plant over LCM udpm) - issue 4.
add_library(svoc_io_lcm STATIC lcm_frontend.cpp)
target_include_directories(svoc_io_lcm PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(svoc_io_lcm PUBLIC svoc_lcm_types svoc_runtime)
svoc_target_options(svoc_io_lcm)
