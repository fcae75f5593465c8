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
add_subdirectory(runtime)  # issue 4: RT machinery
add_subdirectory(hil)      # issue 4: LCM HIL (two processes in a network namespace)
add_subdirectory(fault)    # issue 5: svoc-fault
add_subdirectory(fuzz)     # issue 7: libFuzzer harnesses (and their corpus replay as unit tests)
add_subdirectory(security) # issue 7: command authentication
add_subdirectory(console)  # svoc-console: unit tests of its parts, headless chromium against the HIL
