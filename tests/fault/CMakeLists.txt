# svoc-fault (docs/FAULT_TOOL.md): argument parsing and validation, event plans, bench limits, profiles and presets
# (unit); the SCPI backends against a local TCP server and a pty (integration).
set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_fault_cli LABELS unit SOURCES test_fault_cli.cpp LIBS svoc_fault)
target_compile_definitions(test_fault_cli PRIVATE ${_defs})

svoc_add_test(test_fault_config LABELS unit SOURCES test_fault_config.cpp LIBS svoc_fault)
target_compile_definitions(test_fault_config PRIVATE ${_defs})

svoc_add_test(test_fault_scpi LABELS integration TIMEOUT 120 SOURCES test_fault_scpi.cpp LIBS svoc_fault)
target_compile_definitions(test_fault_scpi PRIVATE ${_defs})

# The virtual target end to end: svoc-plant + svoc-rt in lock-step over LCM udpm, inside
# scripts/netns.sh (private network namespace, multicast on lo only), fault injected from the CLI.
add_executable(test_fault_virtual test_fault_virtual.cpp)
target_link_libraries(test_fault_virtual PRIVATE svoc_fault svoc_lcm_types svoc_security GTest::gtest GTest::gtest_main)
target_include_directories(test_fault_virtual PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)  # auth_test_util.hpp
target_compile_definitions(test_fault_virtual PRIVATE ${_defs}
  SVOC_RT_BIN="$<TARGET_FILE:svoc-rt>" SVOC_PLANT_BIN="$<TARGET_FILE:svoc-plant>")
add_dependencies(test_fault_virtual svoc-rt svoc-plant)
svoc_target_options(test_fault_virtual)
add_test(NAME fault_virtual.PaperPhaseAFaultIntoLockStepHil
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_fault_virtual>
                 --gtest_filter=fault_virtual.PaperPhaseAFaultIntoLockStepHil)
set_tests_properties(fault_virtual.PaperPhaseAFaultIntoLockStepHil PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)

# svoc-fault as a process, stopped mid-plan by SIGINT / SIGTERM / SIGHUP / SIGQUIT: abort + restore
# nominal on the (fake, 127.0.0.1) source, inside scripts/netns.sh.
add_executable(test_fault_signals test_fault_signals.cpp)
target_link_libraries(test_fault_signals PRIVATE svoc_fault GTest::gtest GTest::gtest_main)
target_include_directories(test_fault_signals PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)  # hil_test_util.hpp
target_compile_definitions(test_fault_signals PRIVATE ${_defs} SVOC_FAULT_BIN="$<TARGET_FILE:svoc-fault>")
add_dependencies(test_fault_signals svoc-fault)
svoc_target_options(test_fault_signals)
foreach(sig Sigterm Sighup Sigquit Sigint)
  add_test(NAME fault_signals.${sig}MidPlanAbortsAndRestoresNominal
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_fault_signals>
                   --gtest_filter=fault_signals.${sig}MidPlanAbortsAndRestoresNominal)
  set_tests_properties(fault_signals.${sig}MidPlanAbortsAndRestoresNominal PROPERTIES LABELS integration TIMEOUT 60)
endforeach()
