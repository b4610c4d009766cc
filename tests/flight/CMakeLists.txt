# The generated header, rebuilt whenever quadsun or the scenario changes.
set(TV_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${TV_DIR}/test_vectors.h
  COMMAND quadsun testvectors ${PROJECT_SOURCE_DIR}/scenarios/horyu4.toml --out-dir ${TV_DIR}
  DEPENDS quadsun ${PROJECT_SOURCE_DIR}/scenarios/horyu4.toml
  COMMENT "quadsun testvectors -> ${TV_DIR}")
add_custom_target(flight_test_vectors DEPENDS ${TV_DIR}/test_vectors.h)
quadsun_test(flight_reference_test flight_reference_test.cpp)
add_dependencies(flight_reference_test flight_test_vectors)
target_include_directories(flight_reference_test PRIVATE ${TV_DIR})
