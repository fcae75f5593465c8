# svoc-rt's process logic and the programs' shared pieces (rt_app/app/), in-process.
set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# svoc-rt's stream supervisor (rt_app/app/stream_supervisor.hpp) on a fake clock.
svoc_add_test(test_stream_supervisor LABELS unit SOURCES test_stream_supervisor.cpp
  LIBS svoc_rt_node svoc_malloc_guard)

svoc_add_test(test_data_dir LABELS unit SOURCES test_data_dir.cpp LIBS svoc_data_dir)

# The parameter table as every program loads it: every table validated, cross-table checks, [rt] bounds.
svoc_add_test(test_param_table LABELS unit SOURCES test_param_table.cpp LIBS svoc_param_table)
target_compile_definitions(test_param_table PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# svoc-rt --log under a full disk (/dev/full) and a slow one (a FIFO read slowly).
svoc_add_test(test_log_writer LABELS unit SOURCES test_log_writer.cpp LIBS svoc_rt_node svoc_private_disks)

# svoc-rt's measurement watchdog and stream handling, in-process (RtNode + loopback plant + a
# scripted front end that goes silent / restarts / jumps its counter) on a fake clock, and one
# smoke test on the real lock-step clock. No network.
svoc_add_test(test_rt_watchdog LABELS integration SOURCES test_rt_watchdog.cpp
              LIBS svoc_rt_node svoc_controller_config svoc_plant_config svoc_io_loopback svoc_malloc_guard)
target_compile_definitions(test_rt_watchdog PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Zero heap calls on the RT thread (in-process RtNode + LCM front end + plant node thread).
add_executable(test_rt_alloc test_rt_alloc.cpp)
target_link_libraries(test_rt_alloc PRIVATE svoc_rt_node svoc_plant_node svoc_controller_config svoc_plant_config
                      svoc_malloc_guard GTest::gtest GTest::gtest_main)
target_compile_definitions(test_rt_alloc PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
svoc_target_options(test_rt_alloc)
foreach(case NoHeapCallsOnTheRtThreadOver1e5CyclesWithTelemetryOn NoHeapCallsOnTheRtThreadWhenItDoesTheLcmSocketIoItself)
  add_test(NAME RtThreadAllocation.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_rt_alloc> --gtest_filter=RtThreadAllocation.${case})
  set_tests_properties(RtThreadAllocation.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# svoc-rt's split host half (split_can_host.hpp) against svoc-board-emu's split mode over an in-process
# CAN frame link, side by side with the simulator's link model on the same scenario plant.
svoc_add_test(test_split_can_host LABELS integration TIMEOUT 300 SOURCES test_split_can_host.cpp
  LIBS svoc_rt_node svoc_board_emulator svoc_plant_playback svoc_malloc_guard)
target_compile_definitions(test_split_can_host PRIVATE ${_defs})
