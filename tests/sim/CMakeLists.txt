set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_scenario LABELS unit SOURCES test_scenario.cpp LIBS svoc_sim svoc_controller_config)
target_compile_definitions(test_scenario PRIVATE ${_defs})

svoc_add_test(test_paper_cases LABELS integration TIMEOUT 600 SOURCES test_paper_cases.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_paper_cases PRIVATE ${_defs})

# Acceptance criteria and verdicts on synthetic signals; test matrices.
svoc_add_test(test_acceptance LABELS unit SOURCES test_acceptance.cpp LIBS svoc_sim)
svoc_add_test(test_matrix LABELS unit SOURCES test_matrix.cpp LIBS svoc_sim svoc_controller_config)
target_compile_definitions(test_matrix PRIVATE ${_defs})

# The programs as processes: svoc-envelope (runner, outputs, reproducers), and the exit codes of
# svoc-sim, svoc-log-report and svoc-rt. Envelope.CiMatrixPassesForSvoc asserts the controller's
# verdicts, not the runner's: labels integration (scripts/test.sh) and envelope-acceptance
# (`ctest -L envelope-acceptance` runs it alone).
add_executable(test_envelope test_envelope.cpp)
target_include_directories(test_envelope PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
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

# Result files written whole or not at all, on a full and a read-only tmpfs (private mount namespace).
svoc_add_test(test_output_set LABELS unit SOURCES test_output_set.cpp LIBS svoc_output svoc_private_disks)

# The result-writing and scenario-reading programs as processes: full / read-only disks, interrupted
# runs, reused folders, hostile names and paths, cross-table and rating checks, torn logs.
svoc_add_test(test_result_integrity LABELS integration SOURCES test_result_integrity.cpp
  LIBS svoc_private_disks svoc_lcm_log svoc_lcm_types svoc_output)
target_include_directories(test_result_integrity PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
target_compile_definitions(test_result_integrity PRIVATE ${_defs} SVOC_SIM_BIN="$<TARGET_FILE:svoc-sim>"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>"
  SVOC_BOARD_EMU_BIN="$<TARGET_FILE:svoc-board-emu>" SVOC_LOG_REPORT_BIN="$<TARGET_FILE:svoc-log-report>"
  SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_result_integrity svoc-sim svoc-rt svoc-plant svoc-board-emu svoc-log-report svoc-fault)

# Microgrid scenarios: format, synchronism check, per-rating controllers, the N-branch scenario plant.
svoc_add_test(test_microgrid_scenario LABELS unit SOURCES test_microgrid_scenario.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_microgrid_scenario PRIVATE ${_defs})

# The microgrid acceptance (islanded operation, P and Q sharing, unbalanced loads, grid loss,
# resynchronised reconnection, the scenarios' bus-level criteria) as runs of scenarios/microgrid/ in
# the simulator (label integration: scripts/test.sh runs them).
svoc_add_test(test_microgrid_acceptance LABELS integration TIMEOUT 900 SOURCES test_microgrid_acceptance.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_microgrid_acceptance PRIVATE ${_defs})
svoc_add_test(test_microgrid_q_sharing LABELS integration TIMEOUT 900 SOURCES test_microgrid_q_sharing.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_microgrid_q_sharing PRIVATE ${_defs})
