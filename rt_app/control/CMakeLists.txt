# The controller core: pure, allocation-free math (no sockets, clocks, files or LCM).
add_library(svoc_control STATIC controller.cpp protection.cpp qsg.cpp setpoints.cpp)
target_include_directories(svoc_control PUBLIC ${PROJECT_SOURCE_DIR}/rt_app)
target_link_libraries(svoc_control PUBLIC Eigen3::Eigen)
target_compile_definitions(svoc_control PUBLIC EIGEN_MPL2_ONLY)
svoc_target_options(svoc_control)
