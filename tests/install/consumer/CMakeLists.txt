# A project outside svoc-hil that uses its installed package: find_package(svoc-hil) and the two
# exported libraries. Built by tests/install/install_test.sh against a temporary install prefix.
cmake_minimum_required(VERSION 3.25)
project(svoc_hil_consumer LANGUAGES CXX)
find_package(svoc-hil 0.1 REQUIRED CONFIG)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE svoc-hil::control svoc-hil::board_codec)
