# Start-up configuration helpers (non-RT).
add_library(svoc_config STATIC config/config_reader.cpp)
target_link_libraries(svoc_config PUBLIC tomlplusplus::tomlplusplus)
svoc_target_options(svoc_config)

# Command authentication (docs/HIL.md "Security"): HMAC-SHA256 key files, signer, verifier, [security] table.
add_subdirectory(security)

add_subdirectory(control)

# Loader of the controller's section of the parameter table.
add_library(svoc_controller_config STATIC config/controller_config.cpp)
target_link_libraries(svoc_controller_config PUBLIC svoc_config svoc_control_params)
svoc_target_options(svoc_controller_config)

# Result files written whole or not at all (checked writes, temporary name + rename, output sets).
add_library(svoc_output STATIC output/output_set.cpp output/stop_signal.cpp)
svoc_target_options(svoc_output)

# The scenario model (files, events, windows, acceptance criteria): a leaf, no controller and no plant,
# so the plant, the board emulator and svoc-fault load scenarios without either.
add_library(svoc_scenario STATIC scenario/scenario.cpp scenario/acceptance.cpp scenario/microgrid_scenario.cpp)
target_link_libraries(svoc_scenario PUBLIC svoc_config svoc_output)
svoc_target_options(svoc_scenario)
# The scenario checks against the controller's rating (LoadScenario(path, cp)): the controller's
# header-only setpoint rule, not the controller.
add_library(svoc_scenario_fit STATIC sim/scenario_fit.cpp)
target_link_libraries(svoc_scenario_fit PUBLIC svoc_scenario svoc_control_params)
svoc_target_options(svoc_scenario_fit)

# Inverter k's controller parameters from a microgrid scenario (rating, line-drop compensation): the
# controller's parameter types, not the controller; svoc-sim, svoc-rt and svoc-log-report use it.
add_library(svoc_inverter_controller STATIC scenario/inverter_controller.cpp)
target_link_libraries(svoc_inverter_controller PUBLIC svoc_scenario svoc_control_params)
svoc_target_options(svoc_inverter_controller)

# The simulator's run metrics (one-cycle series, windows, events, sequence metrics).
add_library(svoc_metrics STATIC sim/metrics.cpp)
target_link_libraries(svoc_metrics PUBLIC svoc_scenario svoc_microgrid_playback)
svoc_target_options(svoc_metrics)

# The in-process lock-step runner, setpoint playback and metrics (offline simulator; not real-time).
add_library(svoc_sim STATIC sim/setpoint_player.cpp sim/runner.cpp
                             sim/timeseries.cpp sim/verdicts.cpp sim/matrix.cpp sim/microgrid_runner.cpp sim/split_bench.cpp)
target_link_libraries(svoc_sim PUBLIC svoc_metrics svoc_microgrid_playback svoc_inverter_controller svoc_control svoc_config svoc_scenario svoc_scenario_fit svoc_plant_playback
                      svoc_plant_solver svoc_output svoc_board_split PRIVATE nlohmann_json::nlohmann_json)
svoc_target_options(svoc_sim)

# Real-time machinery: process setup, SPSC queues, cyclic runner.
find_package(Threads REQUIRED)
add_subdirectory(runtime)

# svoc-fault's library: units, event plans, bench limits, SCPI profiles, targets, CLI (docs/FAULT_TOOL.md).
add_subdirectory(fault)

# The parameter table (config/svoc.toml) as every program loads it (param_table/): all its tables,
# cross-table checks.
add_library(svoc_param_table STATIC param_table/param_table.cpp param_table/hil_config.cpp)
target_link_libraries(svoc_param_table PUBLIC svoc_controller_config svoc_plant_config svoc_security svoc_runtime svoc_board_split)
svoc_target_options(svoc_param_table)

# Where the programs find config/, scenarios/ and scripts/ (config/data_dir.hpp): <prefix>/share/svoc-hil beside
# the installed bin/, or the source tree for the programs of this build tree. Only this file knows the paths.
file(RELATIVE_PATH _bin_to_data "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}/svoc-hil")
add_library(svoc_data_dir STATIC config/data_dir.cpp)
target_compile_definitions(svoc_data_dir PRIVATE SVOC_BIN_TO_DATA="${_bin_to_data}" SVOC_DATA_SUBDIR="${SVOC_INSTALL_DATADIR}"
                           SVOC_BUILD_DIR="${PROJECT_BINARY_DIR}" SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(svoc_data_dir)

add_subdirectory(app)
