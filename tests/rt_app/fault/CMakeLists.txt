# svoc-fault (docs/FAULT_TOOL.md): argument parsing and validation, event plans, bench limits, profiles and presets
# (unit); the SCPI backends against a local TCP server and a pty (integration).
set(_defs SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

svoc_add_test(test_fault_cli LABELS unit SOURCES test_fault_cli.cpp LIBS svoc_fault)
target_compile_definitions(test_fault_cli PRIVATE ${_defs})

svoc_add_test(test_fault_config LABELS unit SOURCES test_fault_config.cpp LIBS svoc_fault)
target_compile_definitions(test_fault_config PRIVATE ${_defs})

svoc_add_test(test_fault_scpi LABELS integration TIMEOUT 120 SOURCES test_fault_scpi.cpp LIBS svoc_fault)
target_compile_definitions(test_fault_scpi PRIVATE ${_defs})
