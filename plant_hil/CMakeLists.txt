# Virtual plant: equations (model/) apart from integration (solver/, the only code that includes SUNDIALS).
add_subdirectory(model)
add_subdirectory(solver)
add_subdirectory(playback)  # the plant side of a scenario's playback
add_subdirectory(loopback)  # svoc-rt's loopback front end: the exact plant inside the front end
add_subdirectory(app)  # svoc-plant
add_subdirectory(board_emulator)  # gate-driver board emulator (SocketCAN or serial)
