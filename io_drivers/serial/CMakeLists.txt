# Serial front end to the gate-driver board (termios2 raw tty, COBS + CRC-16).
add_library(svoc_io_serial STATIC serial_port.cpp serial_frontend.cpp)
target_include_directories(svoc_io_serial PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(svoc_io_serial PUBLIC svoc_board_codec Threads::Threads)
svoc_target_options(svoc_io_serial)
