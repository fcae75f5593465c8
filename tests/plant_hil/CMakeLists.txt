# Virtual plant tests (label unit) and the plant step benchmark (label benchmark).
svoc_add_test(test_plant_hil LABELS unit
  SOURCES test_plant_steady_state.cpp test_plant_solvers.cpp test_grid_emulator.cpp
          test_plant_limits.cpp test_plant_config.cpp
          test_network_equality.cpp test_network_steady_state.cpp test_network_solvers.cpp
          test_network_breaker.cpp
  LIBS svoc_plant_solver svoc_plant_config)
target_compile_definitions(test_plant_hil PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_plant_alloc LABELS unit
  SOURCES test_plant_alloc.cpp
  LIBS svoc_plant_solver svoc_malloc_guard)

add_executable(bench_plant bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE svoc_plant_solver benchmark::benchmark)
svoc_target_options(bench_plant)
add_test(NAME bench_plant COMMAND bench_plant --benchmark_min_time=0.01)
set_tests_properties(bench_plant PROPERTIES LABELS benchmark TIMEOUT 120)

# The board's missed-command watchdog and svoc-plant's use of it, on a fake clock (the sample counter).
svoc_add_test(test_command_watchdog LABELS unit
  SOURCES test_command_watchdog.cpp
  LIBS svoc_plant_node svoc_board_session)
