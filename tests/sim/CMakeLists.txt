set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_scenario LABELS unit SOURCES test_scenario.cpp LIBS svoc_sim)
target_compile_definitions(test_scenario PRIVATE ${_defs})

svoc_add_test(test_paper_cases LABELS integration TIMEOUT 600 SOURCES test_paper_cases.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_paper_cases PRIVATE ${_defs})
