# lcm_types: LCM message definitions, generated with lcm-gen at build time - issue 4.
# Debian's LCM 1.3.1 ships no CMake config and no lcm_wrap_types: lcm-gen is driven by a custom command.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET GLOBAL lcm)
find_program(LCM_GEN lcm-gen REQUIRED)

set(_lcm_types measurement_t command_t setpoint_t setpoint_ack_t grid_event_t grid_event_ack_t
               telemetry_t telemetry_batch_t status_t)
set(_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/include)
set(_srcs)
set(_hpps)
foreach(t ${_lcm_types})
  list(APPEND _srcs ${CMAKE_CURRENT_SOURCE_DIR}/${t}.lcm)
  list(APPEND _hpps ${_gen_dir}/svoc_lcm/${t}.hpp)
endforeach()
add_custom_command(
  OUTPUT ${_hpps}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen_dir}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${_gen_dir} ${_srcs}
  DEPENDS ${_srcs}
  COMMENT "lcm-gen: C++ types svoc_lcm::*"
  VERBATIM)
add_custom_target(svoc_lcm_types_gen DEPENDS ${_hpps})

# Header-only generated types; SYSTEM so the generated code's warnings do not break -Werror.
add_library(svoc_lcm_types INTERFACE)
target_include_directories(svoc_lcm_types SYSTEM INTERFACE ${_gen_dir})
target_link_libraries(svoc_lcm_types INTERFACE PkgConfig::LCM)
# LCM 1.3.1's lcm_coretypes.h decodes doubles through an int64_t* cast: with strict aliasing (-O2)
# the compiler may drop the stores and a decoded double reads as 0 (seen: NaN setpoints decoded as
# 0.0 and accepted). Every user of the generated types compiles without strict aliasing.
target_compile_options(svoc_lcm_types INTERFACE -fno-strict-aliasing)
add_dependencies(svoc_lcm_types svoc_lcm_types_gen)
