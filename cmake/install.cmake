# cmake --install: the programs, the shipped data, the systemd unit, and the controller core and board
# codecs as a CMake package (find_package(svoc-hil): svoc-hil::control, svoc-hil::board_codec).
# Layout (GNUInstallDirs; README "Install"):
#   bin/                          svoc-sim svoc-rt svoc-plant svoc-fault svoc-board-emu svoc-envelope
#                                 svoc-log-report svoc_bus_budget
#   share/svoc-hil/               config/ scenarios/ scripts/ (the plotting scripts the programs run),
#                                 svoc_board.dbc, lcm_types/*.lcm; the programs find it beside bin/
#                                 (rt_app/config/data_dir.hpp)
#   lib/systemd/system/           svoc-rt.service, ExecStart pointing at this prefix's bin/svoc-rt
#   include/svoc-hil/             rt_app/control/*.hpp, rt_app/common/*.hpp, io_drivers/board/*.hpp (the
#                                 repository's paths: the headers include each other by them)
#   lib/ (CMAKE_INSTALL_LIBDIR)   libsvoc_control.a, libsvoc_board_codec.a, cmake/svoc-hil/
include(CMakePackageConfigHelpers)

install(TARGETS svoc-sim svoc-rt svoc-plant svoc-fault svoc-board-emu svoc-envelope svoc-log-report svoc_bus_budget
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${SVOC_INSTALL_DATADIR}/config)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${SVOC_INSTALL_DATADIR}/scenarios)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_run.py ${PROJECT_SOURCE_DIR}/scripts/envelope_plots.py
        DESTINATION ${SVOC_INSTALL_DATADIR}/scripts)
install(FILES ${PROJECT_SOURCE_DIR}/io_drivers/board/svoc_board.dbc DESTINATION ${SVOC_INSTALL_DATADIR})
file(GLOB _svoc_lcm_defs ${PROJECT_SOURCE_DIR}/lcm_types/*.lcm)
install(FILES ${_svoc_lcm_defs} DESTINATION ${SVOC_INSTALL_DATADIR}/lcm_types)

# The unit names the installed svoc-rt: deploy/svoc-rt.service says /usr/local/bin/svoc-rt (the default
# prefix); at install time that becomes <prefix>/<bindir>/svoc-rt of the prefix really installed to
# (cmake --install --prefix changes it after configuring, so this cannot be done by configure_file).
install(CODE "set(_svoc_unit_src \"${PROJECT_SOURCE_DIR}/deploy/svoc-rt.service\")
set(_svoc_unitdir \"${SVOC_SYSTEMD_UNITDIR}\")
set(_svoc_bindir \"${CMAKE_INSTALL_BINDIR}\")")
install(CODE [[
  if(IS_ABSOLUTE "${_svoc_unitdir}")
    set(_dir "$ENV{DESTDIR}${_svoc_unitdir}")
  else()
    set(_dir "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/${_svoc_unitdir}")
  endif()
  if(IS_ABSOLUTE "${_svoc_bindir}")
    set(_exe "${_svoc_bindir}/svoc-rt")
  else()
    set(_exe "${CMAKE_INSTALL_PREFIX}/${_svoc_bindir}/svoc-rt")
  endif()
  file(READ "${_svoc_unit_src}" _unit)
  string(REPLACE "ExecStart=/usr/local/bin/svoc-rt " "ExecStart=${_exe} " _unit "${_unit}")
  if(NOT _unit MATCHES "ExecStart=${_exe} ")
    message(FATAL_ERROR "svoc-rt.service: no 'ExecStart=/usr/local/bin/svoc-rt ' line to point at ${_exe}")
  endif()
  message(STATUS "Installing: ${_dir}/svoc-rt.service")
  file(MAKE_DIRECTORY "${_dir}")
  file(WRITE "${_dir}/svoc-rt.service" "${_unit}")
  list(APPEND CMAKE_INSTALL_MANIFEST_FILES "${_dir}/svoc-rt.service")
]])

# The library package: the controller core (pure math, Eigen only) and the board protocol codecs (no
# dependencies), static, with the headers they need.
set_target_properties(svoc_control PROPERTIES EXPORT_NAME control)
set_target_properties(svoc_board_codec PROPERTIES EXPORT_NAME board_codec)
install(TARGETS svoc_control svoc_board_codec EXPORT svoc-hil-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/rt_app/control/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/svoc-hil/rt_app/control
        FILES_MATCHING PATTERN "*.hpp")
# The vocabulary the controller core shares with the scenario model (header-only: names, setpoints).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/rt_app/common/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/svoc-hil/rt_app/common
        FILES_MATCHING PATTERN "*.hpp")
# (the link sessions, svoc_board_session, are not part of the package: the host session needs the
# controller's front-end interface)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/io_drivers/board/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/svoc-hil/io_drivers/board
        FILES_MATCHING PATTERN "*.hpp" PATTERN "host_session.hpp" EXCLUDE PATTERN "board_session.hpp" EXCLUDE
        PATTERN "board_logic.hpp" EXCLUDE)
# The per-sample values the board protocol carries (shared with the front-end interface).
install(FILES ${PROJECT_SOURCE_DIR}/io_drivers/sample_values.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/svoc-hil/io_drivers)
set(SVOC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/svoc-hil)
install(EXPORT svoc-hil-targets NAMESPACE svoc-hil:: DESTINATION ${SVOC_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/svoc-hil-config.cmake.in
                              ${PROJECT_BINARY_DIR}/svoc-hil-config.cmake INSTALL_DESTINATION ${SVOC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/svoc-hil-config-version.cmake
                                 COMPATIBILITY SameMinorVersion)  # 0.x: a minor version may break the API
install(FILES ${PROJECT_BINARY_DIR}/svoc-hil-config.cmake ${PROJECT_BINARY_DIR}/svoc-hil-config-version.cmake
        DESTINATION ${SVOC_CMAKE_DIR})
