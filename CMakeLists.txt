cmake_minimum_required(VERSION 3.20)
# HDF5 1.10 on Debian 12 needs the C language enabled.
project(quadsun VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(QUADSUN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(QUADSUN_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(QUADSUN_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CGAL REQUIRED)

# Warnings and sanitizers travel with one INTERFACE target.
add_library(quadsun_options INTERFACE)
target_compile_options(quadsun_options INTERFACE -Wall -Wextra -Wno-unused-parameter)
target_include_directories(quadsun_options INTERFACE ${PROJECT_SOURCE_DIR})
if(QUADSUN_SANITIZE)
  target_compile_options(quadsun_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(quadsun_options INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(geometry)
add_subdirectory(models)
add_subdirectory(sim)
add_subdirectory(cli)

if(QUADSUN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QUADSUN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
