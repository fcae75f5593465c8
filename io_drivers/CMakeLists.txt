# io_drivers: front ends behind one interface (LCM, SocketCAN, serial).
add_subdirectory(lcm)
# Gate-driver board link (docs/BOARD_PROTOCOL.md): pure protocol codec, SocketCAN and serial front ends.
add_subdirectory(board)
add_subdirectory(can)
add_subdirectory(serial)
