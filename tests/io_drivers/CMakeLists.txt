# Gate-driver board link (issue 6). Label unit: pure codecs, bus budget, serial over a pty pair.
# Label vcan: needs SocketCAN (vcan0/vcan1) - run inside the VM: scripts/vmrun.sh -- ctest -L vcan.
svoc_add_test(test_board_codec LABELS unit
  SOURCES test_board_codec.cpp test_bus_budget.cpp test_serial_codec.cpp
  LIBS svoc_board_codec svoc_malloc_guard)

svoc_add_test(test_serial_frontend LABELS unit
  SOURCES test_serial_frontend.cpp
  LIBS svoc_io_serial svoc_malloc_guard)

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
target_link_libraries(svoc_can_demo_sender PRIVATE svoc_io_can)
svoc_target_options(svoc_can_demo_sender)
set(SVOC_CANTOOLS_PYTHON "${CMAKE_BINARY_DIR}/venv/bin/python" CACHE FILEPATH
    "Python with cantools (scripts/test.sh creates the venv)")
add_test(NAME candump_cantools_decode
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/candump_cantools_test.sh
          $<TARGET_FILE:svoc_can_demo_sender> ${SVOC_CANTOOLS_PYTHON}
          ${CMAKE_CURRENT_SOURCE_DIR}/decode_candump.py ${PROJECT_SOURCE_DIR}/io_drivers/board/svoc_board.dbc
          ${CMAKE_CURRENT_BINARY_DIR}/candump_test)
set_tests_properties(candump_cantools_decode PROPERTIES LABELS vcan TIMEOUT 120)

# The board's safety logic (missing / late commands, heartbeat timeout, overcurrent, re-arm).
svoc_add_test(test_board_logic LABELS unit
  SOURCES test_board_logic.cpp
  LIBS svoc_board_logic)

# Controller front end <-> vcan0 <-> board emulator <-> plant, lock-step; gates off when silent.
svoc_add_test(test_board_emulator_vcan LABELS vcan
  SOURCES test_board_emulator_vcan.cpp
  LIBS svoc_board_emulator)

# The same lock-step loop over a pty pair with the serial variant (runs on the host).
svoc_add_test(test_board_emulator_serial LABELS unit
  SOURCES test_board_emulator_serial.cpp
  LIBS svoc_board_emulator_serial)
