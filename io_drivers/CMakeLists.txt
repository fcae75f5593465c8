# io_drivers: front ends behind one interface (LCM, SocketCAN, serial) - issues 4 and 6.
