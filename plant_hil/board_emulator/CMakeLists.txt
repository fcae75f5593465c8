# Gate-driver board emulator (docs/BOARD_PROTOCOL.md): the board's safety logic (pure) and its SocketCAN transport
# driving the virtual plant.
add_library(svoc_board_logic STATIC board_logic.cpp)
target_include_directories(svoc_board_logic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(svoc_board_logic PUBLIC svoc_board_codec)
svoc_target_options(svoc_board_logic)

add_library(svoc_board_emulator STATIC can_board_emulator.cpp)
target_link_libraries(svoc_board_emulator PUBLIC svoc_board_logic svoc_io_can svoc_plant_solver)
svoc_target_options(svoc_board_emulator)

add_library(svoc_board_emulator_serial STATIC serial_board_emulator.cpp)
target_link_libraries(svoc_board_emulator_serial PUBLIC svoc_board_logic svoc_io_serial svoc_plant_solver)
svoc_target_options(svoc_board_emulator_serial)

add_executable(svoc-board-emu svoc_board_emu_main.cpp)
target_link_libraries(svoc-board-emu PRIVATE svoc_board_emulator svoc_board_emulator_serial svoc_plant_config svoc_scenario_fit svoc_plant_playback
                      svoc_param_table svoc_data_dir CLI11::CLI11)
svoc_target_options(svoc-board-emu)
