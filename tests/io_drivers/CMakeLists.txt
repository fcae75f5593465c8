# Tests of io_drivers/, one folder per source folder.

add_subdirectory(board)
add_subdirectory(can)
add_subdirectory(serial)
add_subdirectory(lcm)
