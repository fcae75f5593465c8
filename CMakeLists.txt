cmake_minimum_required(VERSION 3.25)
project(svoc_hil VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# Install layout (cmake --install, README "Install"): programs in bin/, the shipped data (config/,
# scenarios/, scripts/, the board DBC, the LCM definitions) in share/svoc-hil/, the systemd unit in
# lib/systemd/system/, the controller core and codec libraries with their headers and a CMake package
# (find_package(svoc-hil)).
include(GNUInstallDirs)
set(SVOC_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/svoc-hil")
set(SVOC_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING
    "where cmake --install puts svoc-rt.service (relative: below the install prefix)")

# Warnings as errors: for the project's own CI and scripts (scripts/test.sh and the other scripts turn it
# on), not something a user's build inherits (another compiler version may warn where this one does not).
option(SVOC_WERROR "Treat compiler warnings in the project's own code as errors" OFF)

# Fuzzing (docs/FUZZING.md): -DSVOC_FUZZ=ON builds the libFuzzer targets of tests/fuzz/ with
# clang under AddressSanitizer + UBSan, in a build directory of its own (scripts/fuzz.sh: build-fuzz/).
# Every target of such a build is instrumented; the normal (gcc) build is not affected.
option(SVOC_FUZZ "Build the libFuzzer targets (clang only; use a separate build directory)" OFF)
if(SVOC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SVOC_FUZZ=ON needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # fuzzer-no-link: coverage instrumentation everywhere; only the fuzz executables link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g -O1)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

# Dependencies, found as packages (scripts/setup.sh installs them from Debian).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)  # HMAC-SHA256 of the operator commands
find_package(OpenMP REQUIRED)   # SUNDIALS' CMake config needs it
find_package(SUNDIALS 6 REQUIRED CONFIG COMPONENTS arkode nvecserial)

# Our code is built with these warnings (with SVOC_WERROR=ON as errors); third-party headers are SYSTEM
# includes.
function(svoc_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                         -Wno-sign-conversion $<$<BOOL:${SVOC_WERROR}>:-Werror>)
endfunction()

# One include root for every target: the repository root. Every project header is included by its full
# path from here (#include "rt_app/control/params.hpp"); the only other root is lcm-gen's output
# (svoc_lcm_types, SYSTEM). tests/lint/check_layering.sh refuses a spelling that does not resolve from it.
include_directories(${PROJECT_SOURCE_DIR})

enable_testing()
include(GoogleTest)

add_subdirectory(rt_app)
add_subdirectory(plant_hil)
add_subdirectory(io_drivers)
add_subdirectory(lcm_types)
add_subdirectory(tests)

include(cmake/install.cmake)
