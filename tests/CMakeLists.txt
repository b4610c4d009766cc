find_package(GTest REQUIRED)
include(GoogleTest)

function(quadsun_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE quadsun_test_utils GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_library(quadsun_test_utils INTERFACE)
target_link_libraries(quadsun_test_utils INTERFACE quadsun_options)

add_subdirectory(geometry)
add_subdirectory(models)
add_subdirectory(sim)
add_subdirectory(cli)
add_subdirectory(flight)
