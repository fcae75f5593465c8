# Real-time machinery (no control math): process/thread setup, SPSC queues, histograms, the cyclic
# runner and its two clocks.
add_library(svoc_runtime STATIC process_setup.cpp)
target_link_libraries(svoc_runtime PUBLIC Threads::Threads)
svoc_target_options(svoc_runtime)
