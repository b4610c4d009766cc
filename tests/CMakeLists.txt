find_package(GTest REQUIRED)
include(GoogleTest)

# Test programs labelled "long", which the sanitized suite (scripts/sanitize.sh) leaves out: the
# screening comparisons (every test a whole diagnosis search of minutes) and the honesty and front-end
# cases (whole diagnoses of one recording each, ~200 s of the Release suite). The code they run is run
# sanitized by the shorter diagnosis tests (sim_diagnosis_diagnosis_test and the stage tests); under
# ASan (20-50x slower) these programs would add tens of minutes to CI.
set(QUADSUN_LONG_TESTS sim_diagnosis_screening_test sim_diagnosis_honesty_test
  sim_diagnosis_front_end_test)

function(quadsun_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE quadsun_test_utils GTest::gtest_main)
  if(name IN_LIST QUADSUN_LONG_TESTS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS long)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

add_library(quadsun_test_utils INTERFACE)
target_link_libraries(quadsun_test_utils INTERFACE quadsun_options)

add_subdirectory(geometry)
add_subdirectory(models)
add_subdirectory(sim)
add_subdirectory(cli)
add_subdirectory(flight)

# The Python module against the CLI (tests/python, pytest from python3-pytest), the example
# script included. One ctest entry per pytest test file.
if(QUADSUN_BUILD_PYTHON)
  add_test(NAME python_module
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
      ${PROJECT_SOURCE_DIR}/tests/python/test_quadsun.py
      ${PROJECT_SOURCE_DIR}/tests/python/test_package.py
      ${PROJECT_SOURCE_DIR}/tests/python/test_results.py
      ${PROJECT_SOURCE_DIR}/tests/python/test_inputs.py)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;QUADSUN_BINARY=$<TARGET_FILE:quadsun>;MPLBACKEND=Agg"
    TIMEOUT 300)
  # The install routes (cmake --install, pip --target) from this build tree.
  add_test(NAME python_install
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
      ${PROJECT_SOURCE_DIR}/tests/python/test_install.py)
  set_tests_properties(python_install PROPERTIES ENVIRONMENT
    "QUADSUN_BUILD_DIR=${CMAKE_BINARY_DIR}" TIMEOUT 600)
endif()
