# Gate-driver board link (docs/BOARD_PROTOCOL.md). Label unit: pure codecs, bus budget, serial over a pty pair.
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

# The board's safety logic (missing / late commands, heartbeat timeout, overcurrent, re-arm).
svoc_add_test(test_board_logic LABELS unit
  SOURCES test_board_logic.cpp
  LIBS svoc_board_session)

# The link's session, controller side and board side, on a fake clock (no transport).
svoc_add_test(test_board_session LABELS unit
  SOURCES test_board_session.cpp
  LIBS svoc_board_session svoc_malloc_guard)

# Controller front end <-> vcan0 <-> board emulator <-> plant, lock-step; gates off when silent.
svoc_add_test(test_board_emulator_vcan LABELS vcan
  SOURCES test_board_emulator_vcan.cpp
  LIBS svoc_board_emulator svoc_io_can)

# The same lock-step loop over a pty pair with the serial variant (runs on the host).
svoc_add_test(test_board_emulator_serial LABELS unit
  SOURCES test_board_emulator_serial.cpp
  LIBS svoc_board_emulator svoc_io_serial)

# The full HIL loop as processes: svoc-rt --frontend can|serial <-> vcan0 / pty pair <-> svoc-board-emu
# -s SCENARIO, compared with the in-process simulator (bit for bit with the link's quantisation inserted,
# within the scaling-derived bound without it); svoc-rt killed -> the board disables the gates.
# CAN cases: label vcan (VM). The pty case: label integration (host).
add_executable(test_board_hil test_board_hil.cpp)
target_include_directories(test_board_hil PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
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
target_include_directories(test_link_faults PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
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

# The board's portable core (io_drivers/board/core): the per-sample mode's logic on a fake sample
# clock, and the split's inner loop against the controller's double-precision inner loop.
svoc_add_test(test_board_core LABELS unit
  SOURCES test_board_core.cpp test_board_split_loop.cpp test_board_qsg.cpp
  LIBS svoc_board_core svoc_control svoc_malloc_guard)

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
