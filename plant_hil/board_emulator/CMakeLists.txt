# Gate-driver board emulator (docs/BOARD_PROTOCOL.md): the board session (io_drivers/board) over one of two
# transports (SocketCAN, serial) driving the virtual plant.
add_library(svoc_board_emulator STATIC board_emulator.cpp can_board_link.cpp can_split_link.cpp serial_board_link.cpp
            split_board_emulator.cpp split_emu.cpp)
target_link_libraries(svoc_board_emulator PUBLIC svoc_board_session svoc_board_split svoc_param_table svoc_can_socket svoc_serial_port svoc_plant_solver)
svoc_target_options(svoc_board_emulator)

add_executable(svoc-board-emu svoc_board_emu_main.cpp)
target_link_libraries(svoc-board-emu PRIVATE svoc_board_emulator svoc_plant_config svoc_scenario_fit svoc_plant_playback
                      svoc_param_table svoc_data_dir CLI11::CLI11)
svoc_target_options(svoc-board-emu)
