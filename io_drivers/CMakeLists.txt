# io_drivers: front ends behind one interface (LCM, SocketCAN, serial) - issues 4 and 6.
add_subdirectory(lcm)
add_subdirectory(loopback)
# Gate-driver board link (issue 6): pure protocol codec, SocketCAN and serial front ends.
add_subdirectory(board)
add_subdirectory(can)
add_subdirectory(serial)
