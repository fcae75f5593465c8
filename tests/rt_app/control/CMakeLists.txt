# The controller core (rt_app/control/) and its configuration.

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

add_executable(bench_controller bench_controller.cpp)
target_link_libraries(bench_controller PRIVATE ${_common} benchmark::benchmark)
target_compile_definitions(bench_controller PRIVATE ${_defs})
svoc_target_options(bench_controller)
add_test(NAME bench_controller COMMAND bench_controller --benchmark_min_time=0.05)
set_tests_properties(bench_controller PROPERTIES LABELS benchmark)
