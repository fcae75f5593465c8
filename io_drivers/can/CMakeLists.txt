# SocketCAN front end to the gate-driver board (raw sockets, classic + FD).
add_library(svoc_io_can STATIC can_socket.cpp can_frontend.cpp)
target_include_directories(svoc_io_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(svoc_io_can PUBLIC svoc_board_codec)
svoc_target_options(svoc_io_can)
