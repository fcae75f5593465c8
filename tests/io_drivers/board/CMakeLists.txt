# Gate-driver board link (docs/BOARD_PROTOCOL.md). Label unit: pure codecs, bus budget, serial over a pty pair.
# Label vcan: needs SocketCAN (vcan0/vcan1) - run inside the VM: scripts/vmrun.sh -- ctest -L vcan.
svoc_add_test(test_board_codec LABELS unit
  SOURCES test_board_codec.cpp test_bus_budget.cpp test_serial_codec.cpp
  LIBS svoc_board_codec svoc_malloc_guard)

# The board's safety logic (missing / late commands, heartbeat timeout, overcurrent, re-arm).
svoc_add_test(test_board_logic LABELS unit
  SOURCES test_board_logic.cpp
  LIBS svoc_board_session)

# The link's session, controller side and board side, on a fake clock (no transport).
svoc_add_test(test_board_session LABELS unit
  SOURCES test_board_session.cpp
  LIBS svoc_board_session svoc_malloc_guard)

# The board's portable core (io_drivers/board/core): the per-sample mode's logic on a fake sample
# clock, the split's inner loop and QSGs against the controller's double-precision code.
svoc_add_test(test_board_core LABELS unit
  SOURCES test_board_core.cpp test_board_split_loop.cpp test_board_qsg.cpp test_board_regulator.cpp
  LIBS svoc_board_core svoc_control svoc_malloc_guard)

# Protocol v2's split frames (io_drivers/board/core/split_frames.*): round trips, saturation, every
# rejection class, bit flips, n0 widening, the split's bus frames; no heap.
svoc_add_test(test_split_frames LABELS unit
  SOURCES test_split_frames.cpp test_split_board.cpp
  LIBS svoc_board_core svoc_board_codec svoc_malloc_guard)

# The board core cross-compiled for a Cortex-M4F with arm-none-eabi-g++, freestanding, linked
# -nostdlib (fails on any dependency beyond a start-up's memcpy / memset, on heap / exception / RTTI /
# double-precision symbols), its size printed; and its per-sample cost: an instruction trace under
# qemu-system-arm (mps2-an386) weighted with the Cortex-M4 timings, failing above 25 % of the 50 us
# sample at 168 MHz (2100 cycles). Deterministic (instruction counts, not time).
add_test(NAME BoardCoreM4.CompilesFreestandingForTheCortexM4FAndPrintsItsSize
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/board_core_m4.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/board_core_m4)
set_tests_properties(BoardCoreM4.CompilesFreestandingForTheCortexM4FAndPrintsItsSize PROPERTIES LABELS lint TIMEOUT 120)
add_test(NAME BoardCoreM4.PerSampleCostUnderQemuFitsAQuarterOfTheSampleAt168MHz
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/board_core_m4.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/board_core_m4_cost --cost)
set_tests_properties(BoardCoreM4.PerSampleCostUnderQemuFitsAQuarterOfTheSampleAt168MHz PROPERTIES LABELS lint TIMEOUT 600)

# The split control's link: exchange rate and delay from the frame lengths, link specification, the
# wire's quantisation of the split messages.
svoc_add_test(test_split_budget LABELS unit SOURCES test_split_budget.cpp LIBS svoc_board_split)

# Protocol v2's split frames as the codec encodes them decode with cantools and svoc_board.dbc into
# the physical values encoded (within half an LSB), with the counter and an independently recomputed CRC.
add_executable(svoc_split_frames_dump split_frames_dump.cpp)
target_link_libraries(svoc_split_frames_dump PRIVATE svoc_board_core)
svoc_target_options(svoc_split_frames_dump)
set(_svoc_split_py "${SVOC_CANTOOLS_PYTHON}")  # tests/io_drivers/can's cache entry, if already set
if(NOT _svoc_split_py)
  set(_svoc_split_py "${CMAKE_BINARY_DIR}/venv/bin/python")
endif()
add_test(NAME SplitFramesDbc.CantoolsDecodesEverySplitFrameToTheEncodedPhysicalValues
  COMMAND bash -c "$<TARGET_FILE:svoc_split_frames_dump> split_frames.log 40 && ${_svoc_split_py} ${CMAKE_CURRENT_SOURCE_DIR}/decode_split_frames.py ${PROJECT_SOURCE_DIR}/io_drivers/board/svoc_board.dbc split_frames.log 40"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(SplitFramesDbc.CantoolsDecodesEverySplitFrameToTheEncodedPhysicalValues PROPERTIES LABELS unit TIMEOUT 60)
