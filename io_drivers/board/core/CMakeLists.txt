# The board's portable core (README.md here): freestanding C++, built for the host (the board
# emulator runs it, the unit tests test it) and cross-compiled for a Cortex-M4F
# (tests/io_drivers/board/board_core_m4.sh: size and instruction count under QEMU).
add_library(svoc_board_core STATIC board_core.cpp split_loop.cpp board_regulator.cpp board_qsg.cpp split_frames.cpp split_board.cpp)
target_compile_features(svoc_board_core PUBLIC cxx_std_20)
# The same restrictions as on the MCU, so that the host build fails where the cross build would.
target_compile_options(svoc_board_core PRIVATE -fno-exceptions -fno-rtti)
svoc_target_options(svoc_board_core)
