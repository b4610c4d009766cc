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
option(QUADSUN_FUZZ "Build the libFuzzer targets (clang only; implies ASan + UBSan)" OFF)
# The Python module (python/, for Debian's /usr/bin/python3); not under the sanitizers (an
# ASan-built extension cannot load into a Python that was not started with the ASan runtime).
if(QUADSUN_SANITIZE OR QUADSUN_FUZZ)
  set(_quadsun_python_default OFF)
else()
  set(_quadsun_python_default ON)
endif()
option(QUADSUN_BUILD_PYTHON "Build the Python module (pybind11)" ${_quadsun_python_default})
if(QUADSUN_BUILD_PYTHON)
  # The static libraries go into a shared module.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
if(QUADSUN_BUILD_TESTS OR QUADSUN_BUILD_BENCH)
  find_package(CGAL REQUIRED)  # the geometry oracle of the tests and benchmarks only
endif()
find_package(muparser REQUIRED)
find_package(Ceres 2.1 REQUIRED)  # libceres-dev: the diagnosis' joint truthless problem
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)  # libdeflate-dev (no CMake package)

# Warnings and sanitizers travel with one INTERFACE target.
add_library(quadsun_options INTERFACE)
# -Wno-missing-field-initializers: the code initialises aggregates whose members have defaults by
# naming only some of them (designated initializers, trailing members left out), which GCC 12
# reports though the members are initialised (GCC bug 96868 for designated initializers, fixed in
# GCC 14).
target_compile_options(quadsun_options INTERFACE -Wall -Wextra -Wno-unused-parameter
  -Wno-missing-field-initializers)
# GCC 12 reports -Wrestrict inside libstdc++'s char_traits for std::string assignment and
# operator+ at -O2 and above, a false positive (GCC bug 105329, fixed in GCC 13).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(quadsun_options INTERFACE -Wno-restrict)
endif()
# QUADSUN_WERROR: every warning an error (the test command and CI build with it).
option(QUADSUN_WERROR "Treat warnings as errors" OFF)
if(QUADSUN_WERROR)
  target_compile_options(quadsun_options INTERFACE -Werror)
endif()
target_include_directories(quadsun_options INTERFACE ${PROJECT_SOURCE_DIR}
  ${PROJECT_BINARY_DIR}/generated)
# quadsun/version.h: the project's version for what the code writes (sim/version.h.in).
configure_file(sim/version.h.in ${PROJECT_BINARY_DIR}/generated/quadsun/version.h @ONLY)
# Sanitizers: any report is fatal (-fno-sanitize-recover), so a test that triggers one fails.
if(QUADSUN_SANITIZE OR QUADSUN_FUZZ)
  target_compile_options(quadsun_options INTERFACE -fsanitize=address,undefined
    -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(quadsun_options INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(QUADSUN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QUADSUN_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  target_compile_options(quadsun_options INTERFACE -fsanitize=fuzzer-no-link)
endif()

add_subdirectory(geometry)
add_subdirectory(models)
add_subdirectory(sim)
add_subdirectory(cli)
if(QUADSUN_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(QUADSUN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(QUADSUN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(QUADSUN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
