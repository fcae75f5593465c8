# io_drivers: front ends behind one interface (frontend.hpp): LCM, loopback; SocketCAN and serial (issue 6).
add_subdirectory(lcm)
add_subdirectory(loopback)
