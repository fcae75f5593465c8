cmake_minimum_required(VERSION 3.25)
project(svoc_hil VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

# Dependencies, found as packages (scripts/setup.sh installs them from Debian).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED)   # SUNDIALS' CMake config needs it
find_package(SUNDIALS 6 REQUIRED CONFIG COMPONENTS arkode nvecserial)

# Our code is built with warnings as errors; third-party headers are SYSTEM includes.
function(svoc_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                         -Wno-sign-conversion -Werror)
endfunction()

enable_testing()
include(GoogleTest)

add_subdirectory(rt_app)
add_subdirectory(plant_hil)
add_subdirectory(io_drivers)
add_subdirectory(lcm_types)
add_subdirectory(tests)
