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
