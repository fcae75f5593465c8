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

# The Python of the project's venv (scripts/pyvenv.sh: PyPI lcm, aiohttp, selenium), for the console's tests.
set(SVOC_VENV_PYTHON ${PROJECT_SOURCE_DIR}/build/venv/bin/python CACHE FILEPATH "Python of the project's venv")

# The tree mirrors the sources (tests/README.md): tests/<folder>/<subfolder>/ tests <folder>/<subfolder>/,
# tests/system/ runs the programs as processes, tests/support/ holds the helpers every folder shares.
# fuzz/, install/ and lint/ are tool folders.
add_subdirectory(support)
add_subdirectory(rt_app)
add_subdirectory(plant_hil)
add_subdirectory(io_drivers)
add_subdirectory(scripts)  # scripts/: the console's parts, the grid-code report's loader
add_subdirectory(system)   # the programs as processes: LCM HIL in a network namespace, board HIL, CLIs
add_subdirectory(fuzz)     # libFuzzer harnesses (and their corpus replay as unit tests)
add_subdirectory(install)  # cmake --install and find_package(svoc-hil)
add_subdirectory(lint)     # repository hygiene (references, layering)
