# The command-line tool: a thin layer, one file per subcommand. Built as build/quadsun.
add_executable(quadsun main.cpp simulate.cpp geometry.cpp calibrate.cpp errormap.cpp reproduce.cpp trade.cpp testvectors.cpp diagnose.cpp process.cpp recording_options.cpp progress.cpp)
target_link_libraries(quadsun PRIVATE quadsun_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(quadsun PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
