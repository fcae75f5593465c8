# svoc_fault: the library behind svoc-fault (not real-time; start-up and command-line code).
add_library(svoc_fault STATIC units.cpp plan.cpp bench.cpp scpi_profile.cpp link.cpp target.cpp virtual_target.cpp cli.cpp)
# The virtual target speaks the LCM types of lcm_types/; lcm_channels.hpp is header-only.
target_link_libraries(svoc_fault PUBLIC svoc_scenario svoc_config svoc_control_params svoc_security svoc_param_table PRIVATE CLI11::CLI11 svoc_lcm_types svoc_io_lcm)
svoc_target_options(svoc_fault)
