set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_scenario LABELS unit SOURCES test_scenario.cpp LIBS svoc_sim svoc_controller_config)
target_compile_definitions(test_scenario PRIVATE ${_defs})

svoc_add_test(test_paper_cases LABELS integration TIMEOUT 600 SOURCES test_paper_cases.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_paper_cases PRIVATE ${_defs})

# Result files written whole or not at all, on a full and a read-only tmpfs (private mount namespace).
svoc_add_test(test_output_set LABELS unit SOURCES test_output_set.cpp LIBS svoc_output svoc_private_disks)

# The result-writing and scenario-reading programs as processes: full / read-only disks, interrupted
# runs, reused folders, hostile names and paths, cross-table and rating checks, torn logs.
svoc_add_test(test_result_integrity LABELS integration SOURCES test_result_integrity.cpp
  LIBS svoc_private_disks svoc_lcm_log svoc_lcm_types)
target_include_directories(test_result_integrity PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
target_compile_definitions(test_result_integrity PRIVATE ${_defs} SVOC_SIM_BIN="$<TARGET_FILE:svoc-sim>"
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>"
  SVOC_BOARD_EMU_BIN="$<TARGET_FILE:svoc-board-emu>" SVOC_LOG_REPORT_BIN="$<TARGET_FILE:svoc-log-report>")
add_dependencies(test_result_integrity svoc-sim svoc-rt svoc-plant svoc-board-emu svoc-log-report)
