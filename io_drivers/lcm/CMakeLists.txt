# LCM URLs: the one strict parser every tool uses (no dependencies; the config loaders link it too).
add_library(svoc_lcm_url STATIC lcm_url.cpp)
svoc_target_options(svoc_lcm_url)

# LCM front end (svoc-rt <-> svoc-plant over LCM udpm), the bounded udpm receive path and the
# allocation-free send path.
add_library(svoc_io_lcm STATIC lcm_frontend.cpp udpm_receiver.cpp udpm_sender.cpp)
target_link_libraries(svoc_io_lcm PUBLIC svoc_lcm_types svoc_runtime svoc_lcm_url)
svoc_target_options(svoc_io_lcm)
