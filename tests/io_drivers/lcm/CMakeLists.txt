# Codec round trips of every LCM type (no sockets).
svoc_add_test(test_lcm_codec LABELS unit SOURCES test_lcm_codec.cpp LIBS svoc_io_lcm)

# The one LCM URL parser, the [hil] bus checks, the bounded receive path's datagram parse (no sockets).
svoc_add_test(test_lcm_url LABELS unit SOURCES test_lcm_url.cpp LIBS svoc_io_lcm svoc_security)

# The allocation-free udpm send path against LCM's own receiver (netns).
add_executable(test_udpm_sender test_udpm_sender.cpp)
target_link_libraries(test_udpm_sender PRIVATE svoc_io_lcm GTest::gtest GTest::gtest_main)
svoc_target_options(test_udpm_sender)
add_test(NAME UdpmSender COMMAND ${PROJECT_SOURCE_DIR}/scripts/netns.sh $<TARGET_FILE:test_udpm_sender>)
set_tests_properties(UdpmSender PROPERTIES LABELS integration TIMEOUT 60)
