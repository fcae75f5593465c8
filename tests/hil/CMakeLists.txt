# Two-process HIL over real LCM udpm (label integration): run under scripts/netns.sh, a private
# network namespace with multicast on lo only (nothing leaves the machine).
find_program(LCM_LOGGER lcm-logger REQUIRED)
add_executable(test_hil_lcm test_hil_lcm.cpp)
target_link_libraries(test_hil_lcm PRIVATE svoc_sim svoc_controller_config svoc_plant_config svoc_lcm_types
                      svoc_security GTest::gtest GTest::gtest_main)
target_compile_definitions(test_hil_lcm PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>" SVOC_LCM_LOGGER="${LCM_LOGGER}"
  SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_hil_lcm svoc-rt svoc-plant svoc-fault)
# python_log_test.sh makes its key with svoc-fault keygen.
svoc_target_options(test_hil_lcm)
# The network namespace is the launcher: one ctest per gtest case, each in its own namespace.
foreach(case LockStepRunOfAPaperScenarioEqualsTheInProcessSimulatorBitForBit
             RuntimeSetpointsAreValidatedAndGridEventsAcknowledged
             ForgedReplayedAndTamperedCommandsAreRejectedCountedAndChangeNothing)
  add_test(NAME HilLcm.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_hil_lcm> --gtest_filter=HilLcm.${case})
  set_tests_properties(HilLcm.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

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

# Codec round trips of every LCM type (no sockets).
svoc_add_test(test_lcm_codec LABELS unit SOURCES test_lcm_codec.cpp LIBS svoc_io_lcm)

# The one LCM URL parser, the [hil] bus checks, the bounded receive path's datagram parse (no sockets).
svoc_add_test(test_lcm_url LABELS unit SOURCES test_lcm_url.cpp LIBS svoc_io_lcm svoc_security)

# A hostile host on the LCM bus (netns): fragment flooding, forged plant status / commands /
# measurements, the announced end of a run. One ctest per case, each in its own namespace.
add_executable(test_hil_security test_hil_security.cpp)
target_link_libraries(test_hil_security PRIVATE svoc_lcm_types svoc_security GTest::gtest GTest::gtest_main)
target_compile_definitions(test_hil_security PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>" SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_hil_security svoc-rt svoc-plant svoc-fault)
svoc_target_options(test_hil_security)
foreach(case AForgedFragmentFloodNeitherGrowsSvocRtsMemoryNorStallsItsLoop
             AnUnauthenticatedPlantStatusNeitherStopsNorChangesSvocRt
             SvocRtIgnoresPlantStatusWhenItDrivesNoLcmPlant
             EachSideEndsPromptlyWhenThePeerAnnouncesItsEndAndSaysWhy
             ForgedNaNCommandsAreRejectedCountedAndThePlantRunsOn
             ForgedHugeCommandsTripThePlantsOwnOvercurrentProtection
             AForgedFarFutureMeasurementNeitherAdvancesTheScheduleNorOverflowsTheCounters
             UndecodableStatusIsCountedNotPrintedWithoutEnd)
  add_test(NAME HilSecurity.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_hil_security> --gtest_filter=HilSecurity.${case})
  set_tests_properties(HilSecurity.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# The full-rate log read from Python (PyPI lcm in build/venv + lcm-gen'erated Python types).
add_test(NAME HilLcm.PythonReadsTheFullRateLogWithEverySample
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/python_log_test.sh
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(HilLcm.PythonReadsTheFullRateLogWithEverySample PROPERTIES LABELS integration TIMEOUT 300)

# svoc-rt's measurement watchdog and stream handling, in-process (RtNode + loopback plant + a
# scripted front end that goes silent / restarts / jumps its counter) on a fake clock, and one
# smoke test on the real lock-step clock. No network.
svoc_add_test(test_rt_watchdog LABELS integration SOURCES test_rt_watchdog.cpp
              LIBS svoc_rt_node svoc_controller_config svoc_plant_config svoc_io_loopback svoc_malloc_guard)
target_compile_definitions(test_rt_watchdog PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Process-level faults over real LCM (netns): the plant killed mid-run, restarted, operator reset.
add_executable(test_hil_faults test_hil_faults.cpp)
target_link_libraries(test_hil_faults PRIVATE svoc_lcm_types svoc_security GTest::gtest GTest::gtest_main)
target_compile_definitions(test_hil_faults PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>"
  SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>" SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_hil_faults svoc-rt svoc-plant svoc-fault)
svoc_target_options(test_hil_faults)
foreach(case PlantKilledMidRunTripsTheControllerAndAResetResumesOnTheRestartedPlant
             AFullLogDiskLosesOnlyTheLogCountedAndReported ASlowLogDiskLosesOnlyTheLogCountedAndReported)
  add_test(NAME HilFaults.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_hil_faults> --gtest_filter=HilFaults.${case})
  set_tests_properties(HilFaults.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# svoc-rt --log under a full disk (/dev/full) and a slow one (a FIFO read slowly).
svoc_add_test(test_log_writer LABELS unit SOURCES test_log_writer.cpp LIBS svoc_rt_node svoc_private_disks)

# Real hardware needs --arm (svoc-rt --frontend can|serial on a non-virtual device).
add_test(NAME SvocRt.RealHardwareNeedsArming COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/arming_test.sh $<TARGET_FILE:svoc-rt>)
set_tests_properties(SvocRt.RealHardwareNeedsArming PROPERTIES LABELS unit TIMEOUT 120)

# The virtual plant's command watchdog on the wall clock (in-process plant node, real LCM, netns).
add_executable(test_plant_watchdog test_plant_watchdog.cpp)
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

# Command authentication at start-up (docs/HIL.md "Security"): no key / an unprotected or short key /
# ttl > 0 without [hil] allow_lan: svoc-rt and svoc-plant refuse to start (exit 2, message names the fix).
# Inside scripts/netns.sh although nothing should open the network: should a check regress, the
# refused URLs (ttl=1) must still not reach a real network.
add_test(NAME Security.ProcessesRefuseToStartWithoutAUsableKeyOrOnALanUrl
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/auth_startup_test.sh
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Security.ProcessesRefuseToStartWithoutAUsableKeyOrOnALanUrl PROPERTIES LABELS unit TIMEOUT 120)

# Command-line values accepted or ignored silently before (--histogram, --steps, svoc-board-emu's
# default config, the start line after a refused SCHED_FIFO). Nothing should open the network; inside
# scripts/netns.sh all the same (a regressed --steps check would start svoc-plant's LCM).
add_test(NAME SvocRt.CommandLineValuesAreCheckedAndTheStartLineSaysWhatTheLoopGot
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_args_test.sh
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(SvocRt.CommandLineValuesAreCheckedAndTheStartLineSaysWhatTheLoopGot PROPERTIES LABELS unit TIMEOUT 120)

# The parameter table as every program loads it: every table validated, cross-table checks, [rt] bounds.
svoc_add_test(test_param_table LABELS unit SOURCES test_param_table.cpp LIBS svoc_param_table)
target_compile_definitions(test_param_table PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The transport's own speed: a plain LCM udpm ping-pong between two processes with the HIL's
# messages (scripts/hil_throughput.sh prints it beside the lock-step HIL and the ratio). As a ctest
# (label benchmark) it only checks that every round trip is answered.
add_executable(bench_lcm_pingpong bench_lcm_pingpong.cpp)
target_link_libraries(bench_lcm_pingpong PRIVATE svoc_io_lcm)
svoc_target_options(bench_lcm_pingpong)
add_test(NAME bench_lcm_pingpong
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:bench_lcm_pingpong> --count 2000 --warmup 100)
set_tests_properties(bench_lcm_pingpong PROPERTIES LABELS benchmark TIMEOUT 120 RUN_SERIAL TRUE)

# The allocation-free udpm send path against LCM's own receiver (netns).
add_executable(test_udpm_sender test_udpm_sender.cpp)
target_link_libraries(test_udpm_sender PRIVATE svoc_io_lcm GTest::gtest GTest::gtest_main)
svoc_target_options(test_udpm_sender)
add_test(NAME UdpmSender COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_udpm_sender>)
set_tests_properties(UdpmSender PROPERTIES LABELS integration TIMEOUT 60)
