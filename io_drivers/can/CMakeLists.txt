# The SocketCAN transport (raw sockets, classic + FD, error frames, timestamps), used by the controller's
# front end and by the board emulator.
add_library(svoc_can_socket STATIC can_socket.cpp)
target_link_libraries(svoc_can_socket PUBLIC svoc_board_codec)
svoc_target_options(svoc_can_socket)

# The controller's front end to the gate-driver board over SocketCAN: the host session over the socket.
add_library(svoc_io_can STATIC can_frontend.cpp)
target_link_libraries(svoc_io_can PUBLIC svoc_can_socket svoc_board_session)
svoc_target_options(svoc_io_can)
