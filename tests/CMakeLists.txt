# svoc_add_test(<name> LABELS <label>... SOURCES <src>... [LIBS <lib>...] [TIMEOUT s])
# One GoogleTest executable, registered with ctest test by test, labelled.
function(svoc_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LABELS;SOURCES;LIBS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  svoc_target_options(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(support)
add_subdirectory(rt_app)
add_subdirectory(plant_hil)
add_subdirectory(sim)
add_subdirectory(io_drivers)
add_subdirectory(runtime)  # RT machinery
add_subdirectory(hil)      # LCM HIL (two processes in a network namespace)
add_subdirectory(fault)    # svoc-fault
add_subdirectory(fuzz)     # libFuzzer harnesses (and their corpus replay as unit tests)
add_subdirectory(security) # command authentication
add_subdirectory(console)  # svoc-console: unit tests of its parts, headless chromium against the HIL
add_subdirectory(install)  # cmake --install and find_package(svoc-hil)
add_subdirectory(lint)     # repository hygiene (label lint)
