# SocketCAN (label vcan: needs vcan0/vcan1, run inside the VM: scripts/vmrun.sh -- ctest -L vcan).

# SocketCAN pieces that need no interface (error-frame decoding, the bus-budget refusal).
svoc_add_test(test_can_unit LABELS unit
  SOURCES test_can_unit.cpp
  LIBS svoc_io_can)

# On vcan0 inside the VM (label vcan): round trips classic + FD, filters, error frames, interface
# down, kernel drop counter, tx queue full, zero allocation.
svoc_add_test(test_can_vcan LABELS vcan
  SOURCES test_can_vcan.cpp
  LIBS svoc_io_can svoc_malloc_guard)

# candump -l of a deterministic frame sequence decodes with cantools and the project's DBC.
add_executable(svoc_can_demo_sender can_demo_sender.cpp)
target_link_libraries(svoc_can_demo_sender PRIVATE svoc_can_socket)
svoc_target_options(svoc_can_demo_sender)
set(SVOC_CANTOOLS_PYTHON "${CMAKE_BINARY_DIR}/venv/bin/python" CACHE FILEPATH
    "Python with cantools (scripts/test.sh creates the venv)")
add_test(NAME candump_cantools_decode
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/candump_cantools_test.sh
          $<TARGET_FILE:svoc_can_demo_sender> ${SVOC_CANTOOLS_PYTHON}
          ${CMAKE_CURRENT_SOURCE_DIR}/decode_candump.py ${PROJECT_SOURCE_DIR}/io_drivers/board/svoc_board.dbc
          ${CMAKE_CURRENT_BINARY_DIR}/candump_test)
set_tests_properties(candump_cantools_decode PROPERTIES LABELS vcan TIMEOUT 120)
