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

# Result files written whole or not at all, on a full and a read-only tmpfs (private mount namespace).
svoc_add_test(test_output_set LABELS unit SOURCES test_output_set.cpp LIBS svoc_output svoc_private_disks)

# Microgrid scenarios: format, per-rating controllers (the synchronism check and the N-branch scenario
# plant: tests/plant_hil/playback/).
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

# The split control over a link model in the simulator (the board's core every sample, the host half
# at the exchange rate, quantisation, frame loss and outages): label integration.
svoc_add_test(test_split_link LABELS integration TIMEOUT 300 SOURCES test_split_link.cpp
  LIBS svoc_sim svoc_controller_config svoc_plant_config)
target_compile_definitions(test_split_link PRIVATE ${_defs})
