add_library(svoc_malloc_guard STATIC malloc_guard.cpp)
svoc_target_options(svoc_malloc_guard)

# The fault-injecting link layer: serial pty <-> proxy <-> pty, CAN vcan0 <-> vcan1 gateway.
find_package(Threads REQUIRED)
add_library(svoc_faulty_link STATIC faulty_link.cpp)
target_link_libraries(svoc_faulty_link PUBLIC svoc_board_codec svoc_serial_port Threads::Threads)
svoc_target_options(svoc_faulty_link)

# A small (ENOSPC) and a read-only tmpfs in a private user + mount namespace (data-integrity tests).
add_library(svoc_private_disks STATIC private_disks.cpp)
target_link_libraries(svoc_private_disks PUBLIC GTest::gtest)
svoc_target_options(svoc_private_disks)
