# Tests of plant_hil/: model/, solver/, playback/, app/ (svoc-plant's node), board_emulator/.

# Virtual plant tests (label unit) and the plant step benchmark (label benchmark).
svoc_add_test(test_plant_hil LABELS unit
  SOURCES model/test_plant_steady_state.cpp solver/test_plant_solvers.cpp model/test_grid_emulator.cpp
          model/test_plant_limits.cpp model/test_plant_config.cpp
          model/test_network_equality.cpp model/test_network_steady_state.cpp solver/test_network_solvers.cpp
          model/test_network_breaker.cpp
  LIBS svoc_plant_solver svoc_plant_config)
target_compile_definitions(test_plant_hil PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_plant_alloc LABELS unit
  SOURCES solver/test_plant_alloc.cpp
  LIBS svoc_plant_solver svoc_malloc_guard)

add_executable(bench_plant solver/bench_plant.cpp)
target_link_libraries(bench_plant PRIVATE svoc_plant_solver benchmark::benchmark)
svoc_target_options(bench_plant)
add_test(NAME bench_plant COMMAND bench_plant --benchmark_min_time=0.01)
set_tests_properties(bench_plant PROPERTIES LABELS benchmark TIMEOUT 120)

# The plant side of a scenario's playback (plant_hil/playback/): the one-cycle meter, the microgrid's
# synchronism-check relay and the N-branch scenario plant's events (label unit).
svoc_add_test(test_plant_playback LABELS unit
  SOURCES playback/test_cycle_meter.cpp playback/test_microgrid_playback.cpp
  LIBS svoc_microgrid_playback svoc_plant_config)
target_compile_definitions(test_plant_playback PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The virtual plant's command watchdog on the wall clock (in-process plant node, real LCM, netns).
add_executable(test_plant_watchdog app/test_plant_watchdog.cpp)
target_link_libraries(test_plant_watchdog PRIVATE svoc_plant_node svoc_plant_config GTest::gtest GTest::gtest_main)
target_compile_definitions(test_plant_watchdog PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(test_plant_watchdog)
add_test(NAME PlantWatchdog.SmokeOnTheWallClockASilentControllerTurnsTheGatesOffAndAnAnswerTurnsThemOn
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_plant_watchdog>
                 --gtest_filter=PlantWatchdog.*)
set_tests_properties(PlantWatchdog.SmokeOnTheWallClockASilentControllerTurnsTheGatesOffAndAnAnswerTurnsThemOn
                     PROPERTIES LABELS integration TIMEOUT 120 RUN_SERIAL TRUE)
add_test(NAME PlantWallClock.OnAFakeClockLateCyclesAreOverrunsWhosePeriodsAreSkippedAndEverySampleIsStepped
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_plant_watchdog>
                 --gtest_filter=PlantWallClock.*)
set_tests_properties(PlantWallClock.OnAFakeClockLateCyclesAreOverrunsWhosePeriodsAreSkippedAndEverySampleIsStepped
                     PROPERTIES LABELS integration TIMEOUT 60)

# The board's missed-command watchdog and svoc-plant's use of it, on a fake clock (the sample counter).
svoc_add_test(test_command_watchdog LABELS unit
  SOURCES app/test_command_watchdog.cpp
  LIBS svoc_plant_node svoc_board_session)

# Controller front end <-> vcan0 <-> board emulator <-> plant, lock-step; gates off when silent.
svoc_add_test(test_board_emulator_vcan LABELS vcan
  SOURCES board_emulator/test_board_emulator_vcan.cpp
  LIBS svoc_board_emulator svoc_io_can)

# The same lock-step loop over a pty pair with the serial variant (runs on the host).
# The board's split mode against the plant, with a host made of protocol v2's codec, over an in-memory
# loopback (no sockets): equal to the in-process run bit for bit; stale reference -> gates off, trip.
svoc_add_test(test_split_board_emulator LABELS unit
  SOURCES board_emulator/test_split_board_emulator.cpp
  LIBS svoc_board_emulator)

svoc_add_test(test_board_emulator_serial LABELS unit
  SOURCES board_emulator/test_board_emulator_serial.cpp
  LIBS svoc_board_emulator svoc_io_serial)
