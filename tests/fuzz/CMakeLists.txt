# Fuzz harnesses (docs/FUZZING.md). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput and
# aborts on a broken invariant.
#   -DSVOC_FUZZ=ON (clang, scripts/fuzz.sh, build-fuzz/): <name> is a libFuzzer executable; `fuzz_all`
#     builds them all (and only the libraries they need).
#   normal build (gcc): <name>_replay links the same harness with replay_main.cpp and runs it over every
#     seed of corpus/<name>/ as a ctest (label unit), so the harness logic is exercised without clang.
set(_fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(SVOC_FUZZ)
  add_custom_target(fuzz_all)
endif()

function(svoc_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  if(SVOC_FUZZ)
    set(exe ${name})
  else()
    set(exe ${name}_replay)
  endif()
  add_executable(${exe} ${name}.cpp)
  target_link_libraries(${exe} PRIVATE ${F_LIBS})
  target_compile_definitions(${exe} PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  svoc_target_options(${exe})
  if(SVOC_FUZZ)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all ${exe})
  else()
    target_sources(${exe} PRIVATE replay_main.cpp)
    add_test(NAME fuzz_replay.${name} COMMAND ${exe} ${_fuzz_corpus}/${name})
    set_tests_properties(fuzz_replay.${name} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endfunction()

svoc_add_fuzzer(fuzz_can_codec LIBS svoc_board_codec)
svoc_add_fuzzer(fuzz_can_error LIBS svoc_can_socket)
svoc_add_fuzzer(fuzz_serial_codec LIBS svoc_board_codec)
svoc_add_fuzzer(fuzz_split_frames LIBS svoc_board_core)
svoc_add_fuzzer(fuzz_lcm_measurement LIBS svoc_lcm_types)
svoc_add_fuzzer(fuzz_lcm_command LIBS svoc_lcm_types)
svoc_add_fuzzer(fuzz_lcm_setpoint LIBS svoc_controller_config svoc_control svoc_lcm_types)
svoc_add_fuzzer(fuzz_lcm_grid_event LIBS svoc_plant_node svoc_sim svoc_lcm_types)
svoc_add_fuzzer(fuzz_config LIBS svoc_param_table)
svoc_add_fuzzer(fuzz_scenario LIBS svoc_fault svoc_sim)
svoc_add_fuzzer(fuzz_scpi LIBS svoc_fault)
svoc_add_fuzzer(fuzz_units LIBS svoc_fault)

# The seed generator (normal build; run by hand, see seedgen.cpp).
if(NOT SVOC_FUZZ)
  add_executable(fuzz_seedgen seedgen.cpp)
  target_link_libraries(fuzz_seedgen PRIVATE svoc_board_codec svoc_board_core svoc_lcm_types)
  target_compile_definitions(fuzz_seedgen PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  svoc_target_options(fuzz_seedgen)
endif()

# Regression tests of the fuzzers' findings (normal build).
if(NOT SVOC_FUZZ)
  svoc_add_test(test_fuzz_regressions LABELS unit SOURCES test_fuzz_regressions.cpp
                LIBS svoc_plant_node svoc_fault svoc_lcm_types)
  target_compile_definitions(test_fuzz_regressions PRIVATE SVOC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
