# The programs as processes (label integration, vcan in the VM): svoc-rt, svoc-plant, svoc-board-emu,
# svoc-fault, svoc-sim, svoc-envelope, svoc-log-report over real LCM udpm (inside scripts/netns.sh), vcan
# and pty links, and the shell tests of their command lines.
set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_subdirectory(console)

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

# Real hardware needs --arm (svoc-rt --frontend can|serial on a non-virtual device).
add_test(NAME SvocRt.RealHardwareNeedsArming COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/arming_test.sh $<TARGET_FILE:svoc-rt>)
set_tests_properties(SvocRt.RealHardwareNeedsArming PROPERTIES LABELS unit TIMEOUT 120)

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

# svoc-sim's link options: bad forms exit 2 naming the option and the allowed forms; a split run says
# which link it ran over (no network).
add_test(NAME SvocSim.ALinkOutsideItsFormsExitsTwoAndASplitRunSaysWhichLinkItRanOver
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_link_args_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(SvocSim.ALinkOutsideItsFormsExitsTwoAndASplitRunSaysWhichLinkItRanOver PROPERTIES LABELS unit TIMEOUT 120)

# The transport's own speed: a plain LCM udpm ping-pong between two processes with the HIL's
# messages (scripts/hil_throughput.sh prints it beside the lock-step HIL and the ratio). As a ctest
# (label benchmark) it only checks that every round trip is answered.
add_executable(bench_lcm_pingpong bench_lcm_pingpong.cpp)
target_link_libraries(bench_lcm_pingpong PRIVATE svoc_io_lcm)
svoc_target_options(bench_lcm_pingpong)
add_test(NAME bench_lcm_pingpong
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:bench_lcm_pingpong> --count 2000 --warmup 100)
set_tests_properties(bench_lcm_pingpong PROPERTIES LABELS benchmark TIMEOUT 120 RUN_SERIAL TRUE)

# The full HIL loop as processes: svoc-rt --frontend can|serial <-> vcan0 / pty pair <-> svoc-board-emu
# -s SCENARIO, compared with the in-process simulator (bit for bit with the link's quantisation inserted,
# within the scaling-derived bound without it); svoc-rt killed -> the board disables the gates.
# CAN cases: label vcan (VM). The pty case: label integration (host).
add_executable(test_board_hil test_board_hil.cpp)
target_link_libraries(test_board_hil PRIVATE svoc_sim svoc_controller_config svoc_plant_config svoc_lcm_types
                      svoc_board_codec GTest::gtest GTest::gtest_main)
# The vcan cases run a shortened copy of fig11 (TCG emulation in the VM is slow, see docs/HIL.md).
target_compile_definitions(test_board_hil PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_BOARD_EMU_BIN="$<TARGET_FILE:svoc-board-emu>"
  SVOC_BOARD_HIL_VCAN_SCENARIO="scenarios/hil/fig11_fault_a_0p1_short.toml")
add_dependencies(test_board_hil svoc-rt svoc-board-emu)
svoc_target_options(test_board_hil)
foreach(case CanFdLockStepMatchesTheInProcessSimulator CanClassicLockStepMatchesTheInProcessSimulator
             BoardDisablesTheGatesWhenSvocRtIsKilled)
  add_test(NAME BoardHil.${case} COMMAND test_board_hil --gtest_filter=BoardHil.${case})
  set_tests_properties(BoardHil.${case} PROPERTIES LABELS vcan TIMEOUT 900 RUN_SERIAL TRUE)
endforeach()
# The split HIL over vcan0 (label vcan, VM): svoc-board-emu --mode split <-> the host half in the test,
# the board's frames equal to the in-process run's, the candump -l log decoded with cantools and the DBC.
add_executable(test_split_hil test_split_hil.cpp)
target_link_libraries(test_split_hil PRIVATE svoc_rt_node svoc_board_emulator svoc_plant_playback svoc_lcm_types
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(test_split_hil PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SVOC_BOARD_EMU_BIN="$<TARGET_FILE:svoc-board-emu>" SVOC_CANTOOLS_PYTHON="${CMAKE_BINARY_DIR}/venv/bin/python")
add_dependencies(test_split_hil svoc-board-emu)
svoc_target_options(test_split_hil)
foreach(case OverVcanCanFdOneFiveTheBoardProcessSendsWhatTheInProcessRunSendsAndTheCandumpLogDecodes
             OverVcanClassicCanOneMegabitTheBoardProcessSendsWhatTheInProcessRunSendsAndTheCandumpLogDecodes)
  add_test(NAME SplitHil.${case} COMMAND test_split_hil --gtest_filter=SplitHil.${case})
  set_tests_properties(SplitHil.${case} PROPERTIES LABELS vcan TIMEOUT 900 RUN_SERIAL TRUE)
endforeach()
add_test(NAME BoardHil.SerialPtyLockStepMatchesTheInProcessSimulator
         COMMAND test_board_hil --gtest_filter=BoardHil.SerialPtyLockStepMatchesTheInProcessSimulator)
set_tests_properties(BoardHil.SerialPtyLockStepMatchesTheInProcessSimulator PROPERTIES LABELS integration TIMEOUT 300)

# svoc-rt refuses a board link over its bus budget before opening anything: exit 2, with the highest
# exchange rate that fits (classic CAN at 1 Mbit/s: 1145 Hz; serial at 1 Mbaud: 4078 Hz).
add_test(NAME SvocRt.BoardLinkOverTheBusBudgetIsRefusedWithExit2
  COMMAND bash -c [=[
    out=$("$0" --frontend can --can-variant classic --can-bitrate 1000000 --steps 1 2>&1); rc=$?
    echo "$out"; [[ $rc -eq 2 && $out == *"bus budget"*"highest exchange rate that fits is 1145 Hz"* ]] || exit 1
    out=$("$0" --frontend serial --serial-dev /dev/null --baud 1000000 --steps 1 2>&1); rc=$?
    echo "$out"; [[ $rc -eq 2 && $out == *"bus budget"*"4078 Hz"* ]] || exit 1
  ]=] $<TARGET_FILE:svoc-rt>)
set_tests_properties(SvocRt.BoardLinkOverTheBusBudgetIsRefusedWithExit2 PROPERTIES LABELS unit TIMEOUT 30)

# Link faults (docs/BOARD_PROTOCOL.md, docs/RELIABILITY.md): svoc-rt <-> fault-injecting proxy / gateway <-> svoc-board-emu, as processes.
# Serial (pty) cases on the host (label integration); CAN cases (vcan0 <-> vcan1 gateway) in the VM.
add_executable(test_link_faults test_link_faults.cpp)
target_link_libraries(test_link_faults PRIVATE svoc_faulty_link svoc_lcm_types GTest::gtest GTest::gtest_main)
target_compile_definitions(test_link_faults PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_BOARD_EMU_BIN="$<TARGET_FILE:svoc-board-emu>")
add_dependencies(test_link_faults svoc-rt svoc-board-emu)
svoc_target_options(test_link_faults)
foreach(case SerialCorruptedFramesAreCaughtByTheCrcAndNeverApplied SerialByteStreamBitFlipsNeverApplyACorruptedCommand
             SerialIsolatedDropsAreCountedWithoutTrip SerialBurstOfThreeDroppedCommandsDisablesTheBoardGates
             SerialBurstOfThreeLostMeasurementsTripsTheBoardAndIsAGapAtTheController
             SerialStuckBoardSampleCounterTripsTheControllerStale SerialDuplicatesAreRejectedAsRepeatedWithoutTrip
             SerialReorderedCommandsAreRejectedAsOutOfOrder SerialCablePulledAndReconnected)
  add_test(NAME LinkFaults.${case} COMMAND test_link_faults --gtest_filter=LinkFaults.${case})
  # RUN_SERIAL: a parallel test's load stalls svoc-rt past the board's deadline (the run is then
  # repeated, see RunLink in the test); alone they rarely need it.
  set_tests_properties(LinkFaults.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
foreach(case CanCorruptionIsAnErrorFrameAndALostFrame CanIsolatedDropsDuplicatesAndReorderingAreCountedWithoutTrip
             CanBurstOfThreeDroppedCommandsDisablesTheBoardGates CanStuckBoardSampleCounterTripsTheControllerStale
             CanBusOffAndInterfaceDownRecover)
  add_test(NAME LinkFaults.${case} COMMAND test_link_faults --gtest_filter=LinkFaults.${case})
  set_tests_properties(LinkFaults.${case} PROPERTIES LABELS vcan TIMEOUT 900 RUN_SERIAL TRUE)
endforeach()

# The virtual target end to end: svoc-plant + svoc-rt in lock-step over LCM udpm, inside
# scripts/netns.sh (private network namespace, multicast on lo only), fault injected from the CLI.
add_executable(test_fault_virtual test_fault_virtual.cpp)
target_link_libraries(test_fault_virtual PRIVATE svoc_fault svoc_lcm_types svoc_security GTest::gtest GTest::gtest_main)
target_compile_definitions(test_fault_virtual PRIVATE ${_defs}
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>")
add_dependencies(test_fault_virtual svoc-rt svoc-plant)
svoc_target_options(test_fault_virtual)
add_test(NAME FaultVirtual.APaperPhaseAFaultReachesTheLockStepHil
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_fault_virtual>
                 --gtest_filter=FaultVirtual.APaperPhaseAFaultReachesTheLockStepHil)
set_tests_properties(FaultVirtual.APaperPhaseAFaultReachesTheLockStepHil PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)

# svoc-fault as a process, stopped mid-plan by SIGINT / SIGTERM / SIGHUP / SIGQUIT: abort + restore
# nominal on the (fake, 127.0.0.1) source, inside scripts/netns.sh.
add_executable(test_fault_signals test_fault_signals.cpp)
target_link_libraries(test_fault_signals PRIVATE svoc_fault GTest::gtest GTest::gtest_main)
target_compile_definitions(test_fault_signals PRIVATE ${_defs} SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_fault_signals svoc-fault)
svoc_target_options(test_fault_signals)
foreach(sig Sigterm Sighup Sigquit Sigint)
  add_test(NAME FaultSignals.${sig}MidPlanAbortsAndRestoresNominal
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_fault_signals>
                   --gtest_filter=FaultSignals.${sig}MidPlanAbortsAndRestoresNominal)
  set_tests_properties(FaultSignals.${sig}MidPlanAbortsAndRestoresNominal PROPERTIES LABELS integration TIMEOUT 60)
endforeach()

# The programs as processes: svoc-envelope (runner, outputs, reproducers), and the exit codes of
# svoc-sim, svoc-log-report and svoc-rt. Envelope.CiMatrixPassesForSvoc asserts the controller's
# verdicts, not the runner's: labels integration (scripts/test.sh) and envelope-acceptance
# (`ctest -L envelope-acceptance` runs it alone).
add_executable(test_envelope test_envelope.cpp)
target_link_libraries(test_envelope PRIVATE svoc_lcm_types nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(test_envelope PRIVATE ${_defs} SVOC_ENVELOPE_BIN="$<TARGET_FILE:svoc-envelope>"
  SVOC_SIM_BIN="$<TARGET_FILE:svoc-sim>" SVOC_LOG_REPORT_BIN="$<TARGET_FILE:svoc-log-report>"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>")
add_dependencies(test_envelope svoc-envelope svoc-sim svoc-log-report svoc-rt)
svoc_target_options(test_envelope)
foreach(case KnownVerdictsGiveExitOneAndEveryFailingCaseHasAReproducerThatAgrees AMatrixEveryRunPassesExitsZero
             AProvokedTripFailsTheCasesThatDoNotExpectItWithItsCause BadMatrixFilesExitTwoNamingFileLineAndKey
             CiMatrixRunsEveryCaseAndWritesEveryOutput)
  add_test(NAME Envelope.${case} COMMAND test_envelope --gtest_filter=Envelope.${case})
  set_tests_properties(Envelope.${case} PROPERTIES LABELS integration TIMEOUT 600)
endforeach()
foreach(case SvocSim.ExitCodesSayWhetherTheRunPassedFailedOrWasRefused
             SvocSim.AMicrogridRunExitsThreeNamingTheBusCriterionItMissesAndTwoForAnUnknownOne
             SvocLogReport.ExitCodesSayWhetherTheLoggedRunPassedFailedTrippedOrIsIncomplete
             SvocRt.ExitsThreeWhenTheRunEndsWithALatchedTrip)
  add_test(NAME ${case} COMMAND test_envelope --gtest_filter=${case})
  set_tests_properties(${case} PROPERTIES LABELS integration TIMEOUT 300)
endforeach()
add_test(NAME Envelope.CiMatrixPassesForSvoc COMMAND test_envelope --gtest_filter=Envelope.CiMatrixPassesForSvoc)
set_tests_properties(Envelope.CiMatrixPassesForSvoc PROPERTIES LABELS "integration;envelope-acceptance" TIMEOUT 600)

# The result-writing and scenario-reading programs as processes: full / read-only disks, interrupted
# runs, reused folders, hostile names and paths, cross-table and rating checks, torn logs.
svoc_add_test(test_result_integrity LABELS integration SOURCES test_result_integrity.cpp
  LIBS svoc_private_disks svoc_lcm_log svoc_lcm_types svoc_output)
target_compile_definitions(test_result_integrity PRIVATE ${_defs} SVOC_SIM_BIN="$<TARGET_FILE:svoc-sim>"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>"
  SVOC_BOARD_EMU_BIN="$<TARGET_FILE:svoc-board-emu>" SVOC_LOG_REPORT_BIN="$<TARGET_FILE:svoc-log-report>"
  SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_result_integrity svoc-sim svoc-rt svoc-plant svoc-board-emu svoc-log-report svoc-fault)

# The microgrid over real LCM (netns): one svoc-plant and N svoc-rt processes (--inverter k), bit for
# bit against the in-process microgrid; one inverter ending early stops the run naming it; svoc-fault's
# island / reconnect (signed, acknowledged, refused out of sync). One ctest per case.
add_executable(test_hil_microgrid test_hil_microgrid.cpp)
target_link_libraries(test_hil_microgrid PRIVATE svoc_sim svoc_controller_config svoc_plant_config svoc_lcm_types
                      svoc_security GTest::gtest GTest::gtest_main)
target_compile_definitions(test_hil_microgrid PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>" SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_hil_microgrid svoc-rt svoc-plant svoc-fault)
svoc_target_options(test_hil_microgrid)
foreach(case TwoInverterProcessesInLockStepEqualTheInProcessMicrogridBitForBit
             OneInverterMicrogridKeepsTheSingleInverterChannelsAndEqualsTheInProcessRun
             OneInverterProcessEndingEarlyStopsTheRunAndTheMessageNamesIt
             AKilledInverterProcessStopsTheRunAfterTheGiveUpTimeNamingIt
             IslandAndReconnectFromSvocFaultAreSignedAppliedAndAcknowledged
             IslandWithoutTheKeyIsRefusedAndChangesNothing
             ReconnectIsRefusedWithTheReasonWhileOutOfSync
             AnOperatorReconnectOfADriftedIslandResynchronisesAndCloses
             TwoInvertersWithTwoKeysRunAndEqualTheInProcessMicrogridBitForBit
             AnInverterStartedWithTheOtherInvertersKeyIsRefusedAtOnceNamingIt
             ASetpointToInverterTwoChangesInverterTwosPowerAndNotInverterOnes
             ASetpointOverInverterTwosOwnRatingIsRefusedByItsSvocRtAndReportedAsRejected)
  add_test(NAME HilMicrogrid.${case}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_hil_microgrid> --gtest_filter=HilMicrogrid.${case})
  set_tests_properties(HilMicrogrid.${case} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
