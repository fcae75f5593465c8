set(_common svoc_controller_config svoc_control)
set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_control LABELS unit
  SOURCES test_oscillator.cpp test_sequence.cpp test_frame.cpp test_nested_loop.cpp
          test_fault_estimator.cpp test_config_setpoints.cpp test_protection.cpp
          test_frequency_control.cpp test_q_tracking.cpp test_closed_loop.cpp
  LIBS ${_common})
target_compile_definitions(test_control PRIVATE ${_defs})

svoc_add_test(test_control_alloc LABELS unit SOURCES test_zero_alloc.cpp
  LIBS ${_common} svoc_malloc_guard)
target_compile_definitions(test_control_alloc PRIVATE ${_defs})

# svoc-rt's stream supervisor (rt_app/app/stream_supervisor.hpp) on a fake clock.
svoc_add_test(test_stream_supervisor LABELS unit SOURCES test_stream_supervisor.cpp
  LIBS svoc_rt_node svoc_malloc_guard)

add_executable(bench_controller bench_controller.cpp)
target_link_libraries(bench_controller PRIVATE ${_common} benchmark::benchmark)
target_compile_definitions(bench_controller PRIVATE ${_defs})
svoc_target_options(bench_controller)
add_test(NAME bench_controller COMMAND bench_controller --benchmark_min_time=0.05)
set_tests_properties(bench_controller PROPERTIES LABELS benchmark)

svoc_add_test(test_data_dir LABELS unit SOURCES test_data_dir.cpp LIBS svoc_data_dir)
