# The parameter table as the offline programs read it, and the controller names they accept.
add_library(svoc_sim_config STATIC sim_config.cpp)
target_link_libraries(svoc_sim_config PUBLIC svoc_controller_config svoc_plant_config svoc_control)
svoc_target_options(svoc_sim_config)

# svoc-sim: the offline simulator (controller + plant in one process, lock-step).
add_executable(svoc-sim svoc_sim_main.cpp)
target_link_libraries(svoc-sim PRIVATE svoc_sim svoc_sim_config CLI11::CLI11)
target_compile_definitions(svoc-sim PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(svoc-sim)

# svoc-rt: the real-time controller process (issue 4). The wiring is a library so tests can run it
# in-process (zero-allocation test).
add_library(svoc_rt_node STATIC rt_node.cpp hil_config.cpp log_writer.cpp)
target_link_libraries(svoc_rt_node PUBLIC svoc_sim svoc_control svoc_config svoc_runtime svoc_lcm_types
                      svoc_io_lcm svoc_security)
svoc_target_options(svoc_rt_node)
add_executable(svoc-rt svoc_rt_main.cpp)
target_link_libraries(svoc-rt PRIVATE svoc_rt_node svoc_controller_config svoc_plant_config svoc_io_loopback
                      svoc_io_can svoc_io_serial
                      CLI11::CLI11)
target_compile_definitions(svoc-rt PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(svoc-rt)

# svoc-fault: grid-event injection, virtual (LCM) or real (SCPI) - docs/FAULT_TOOL.md.
add_executable(svoc-fault svoc_fault_main.cpp)
target_link_libraries(svoc-fault PRIVATE svoc_fault)
target_compile_definitions(svoc-fault PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(svoc-fault)

# svoc-log-report: timeseries.csv + metrics.json from a HIL run's LCM log (same format as svoc-sim).
add_executable(svoc-log-report svoc_log_report_main.cpp)
target_link_libraries(svoc-log-report PRIVATE svoc_sim svoc_controller_config svoc_plant_config svoc_lcm_types CLI11::CLI11)
target_compile_definitions(svoc-log-report PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(svoc-log-report)

# svoc-envelope: a test matrix of scenarios run in parallel worker processes, every case judged.
add_library(svoc_envelope STATIC process_pool.cpp envelope_report.cpp)
target_link_libraries(svoc_envelope PUBLIC svoc_sim svoc_config nlohmann_json::nlohmann_json)
svoc_target_options(svoc_envelope)
add_executable(svoc-envelope svoc_envelope_main.cpp)
target_link_libraries(svoc-envelope PRIVATE svoc_envelope svoc_sim_config CLI11::CLI11)
target_compile_definitions(svoc-envelope PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(svoc-envelope svoc-sim)
svoc_target_options(svoc-envelope)
