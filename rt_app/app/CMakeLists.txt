# The LCM log file format: svoc-rt's writer and svoc-log-report's strict reader.
add_library(svoc_lcm_log STATIC lcm_log_format.cpp)
svoc_target_options(svoc_lcm_log)

# The controller names the offline programs accept, and how they run their plotting scripts.
add_library(svoc_program_util STATIC program_util.cpp)
target_link_libraries(svoc_program_util PUBLIC svoc_config)
svoc_target_options(svoc_program_util)

# svoc-sim: the offline simulator (controller + plant in one process, lock-step).
add_executable(svoc-sim svoc_sim_main.cpp)
target_link_libraries(svoc-sim PRIVATE svoc_sim svoc_param_table svoc_program_util svoc_data_dir CLI11::CLI11)
svoc_target_options(svoc-sim)

# svoc-rt: the real-time controller process (docs/HIL.md). The wiring is a library so tests can run it
# in-process (zero-allocation test).
add_library(svoc_rt_node STATIC rt_node.cpp stream_supervisor.cpp control_cycle.cpp ops_bridge.cpp log_writer.cpp
            split_can_host.cpp split_rt_loop.cpp)
target_link_libraries(svoc_rt_node PUBLIC svoc_sim svoc_control svoc_config svoc_runtime svoc_lcm_types
                      svoc_io_lcm svoc_security svoc_param_table svoc_lcm_log svoc_board_split)
svoc_target_options(svoc_rt_node)
add_executable(svoc-rt svoc_rt_main.cpp)
target_link_libraries(svoc-rt PRIVATE svoc_rt_node svoc_inverter_controller svoc_controller_config svoc_plant_config svoc_io_loopback svoc_program_util
                      svoc_io_can svoc_io_serial svoc_data_dir
                      CLI11::CLI11)
svoc_target_options(svoc-rt)

# svoc-fault: grid-event injection, virtual (LCM) or real (SCPI) - docs/FAULT_TOOL.md.
add_executable(svoc-fault svoc_fault_main.cpp)
target_link_libraries(svoc-fault PRIVATE svoc_fault svoc_data_dir)
svoc_target_options(svoc-fault)

# svoc-log-report: timeseries.csv + metrics.json from a HIL run's LCM log (same format as svoc-sim).
add_executable(svoc-log-report svoc_log_report_main.cpp)
target_link_libraries(svoc-log-report PRIVATE svoc_sim svoc_param_table svoc_program_util svoc_lcm_log svoc_lcm_types svoc_data_dir CLI11::CLI11)
svoc_target_options(svoc-log-report)

# svoc-envelope: a test matrix of scenarios run in parallel worker processes, every case judged.
add_library(svoc_envelope STATIC process_pool.cpp envelope_report.cpp)
target_link_libraries(svoc_envelope PUBLIC svoc_sim svoc_config svoc_output nlohmann_json::nlohmann_json)
svoc_target_options(svoc_envelope)
add_executable(svoc-envelope svoc_envelope_main.cpp)
target_link_libraries(svoc-envelope PRIVATE svoc_envelope svoc_param_table svoc_program_util svoc_data_dir CLI11::CLI11)
add_dependencies(svoc-envelope svoc-sim)
svoc_target_options(svoc-envelope)
