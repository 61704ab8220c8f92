cmake_minimum_required(VERSION 3.25)
project(teleop VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TELEOP_WERROR "Treat warnings in the project's own code as errors" ON)
option(TELEOP_BUILD_TESTS "Build the tests" ON)
option(TELEOP_BUILD_BENCH "Build the benchmarks" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CycloneDDS 0.10 REQUIRED)
find_package(mujoco 2.2 REQUIRED)  # Debian libmujoco-dev (its CMake file needs libqhull-dev)
find_package(Threads REQUIRED)

# Warnings for the project's own targets (generated IDL code is exempt).
add_library(teleop_warnings INTERFACE)
target_compile_options(teleop_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wnull-dereference
  -Wno-restrict  # GCC 12 false positives inside libstdc++ string concatenation (GCC PR 105329)
  $<$<BOOL:${TELEOP_WERROR}>:-Werror>>)

include(GNUInstallDirs)

add_subdirectory(idl)
add_subdirectory(transport)
add_subdirectory(control)
add_subdirectory(drive)
add_subdirectory(scenario)
add_subdirectory(record)
add_subdirectory(launch)
add_subdirectory(process)
foreach(proc plant_sim master_node slave_node function_coordinator)
  add_subdirectory(${proc})
endforeach()
add_subdirectory(tools)

if(TELEOP_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/deploy/CMakeLists.txt)
  add_subdirectory(deploy)
endif()

if(TELEOP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
