quadsun_test(cli_test cli_test.cpp)
add_dependencies(cli_test quadsun)
target_link_libraries(cli_test PRIVATE quadsun_geometry_reference nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE QUADSUN_BINARY="$<TARGET_FILE:quadsun>"
  QUADSUN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
quadsun_test(cli_bad_inputs_test bad_inputs_test.cpp)
add_dependencies(cli_bad_inputs_test quadsun)
target_compile_definitions(cli_bad_inputs_test PRIVATE QUADSUN_BINARY="$<TARGET_FILE:quadsun>"
  QUADSUN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
quadsun_test(cli_reliability_test reliability_test.cpp)
add_dependencies(cli_reliability_test quadsun)
target_compile_definitions(cli_reliability_test PRIVATE QUADSUN_BINARY="$<TARGET_FILE:quadsun>"
  QUADSUN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
