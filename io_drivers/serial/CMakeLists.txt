# The serial transport (termios2 raw tty, Bnnn or BOTHER), used by the controller's front end and by the
# board emulator.
add_library(svoc_serial_port STATIC serial_port.cpp)
svoc_target_options(svoc_serial_port)

# The controller's front end to the gate-driver board over a serial line (COBS + CRC-16): the host session
# over the port.
add_library(svoc_io_serial STATIC serial_frontend.cpp)
find_package(Threads REQUIRED)
target_link_libraries(svoc_io_serial PUBLIC svoc_serial_port svoc_board_session Threads::Threads)
svoc_target_options(svoc_io_serial)
