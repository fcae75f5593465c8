# The controller core: pure, allocation-free math (no sockets, clocks, files or LCM).
add_library(svoc_control STATIC controller.cpp protection.cpp qsg.cpp setpoints.cpp split_host.cpp)
target_include_directories(svoc_control INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/svoc-hil>)
target_link_libraries(svoc_control PUBLIC Eigen3::Eigen)
target_compile_definitions(svoc_control PUBLIC EIGEN_MPL2_ONLY)
target_compile_features(svoc_control PUBLIC cxx_std_20)
svoc_target_options(svoc_control)

# The controller's parameter and setpoint types with their header-only rules (params.hpp,
# setpoints.hpp, oscillator.hpp, common/): what the parameter-table and scenario loaders need,
# without linking the controller itself.
add_library(svoc_control_params INTERFACE)
