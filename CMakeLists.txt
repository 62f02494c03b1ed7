cmake_minimum_required(VERSION 3.25)
project(pickahead VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(PICKAHEAD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PICKAHEAD_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

find_package(Threads REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(mujoco REQUIRED)

# Warnings for our own targets only (third-party headers come in as SYSTEM).
add_library(pickahead_warnings INTERFACE)
target_compile_options(pickahead_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(src)

if(PICKAHEAD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PICKAHEAD_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# A developer's own throwaway targets (git-ignored).
include(${PROJECT_SOURCE_DIR}/local.cmake OPTIONAL)
