# The command-line tool: a thin layer, one file per subcommand. Built as build/quadsun.
add_executable(quadsun main.cpp simulate.cpp geometry.cpp calibrate.cpp errormap.cpp reproduce.cpp trade.cpp testvectors.cpp diagnose.cpp process.cpp recording_options.cpp progress.cpp scenario_path.cpp)
target_link_libraries(quadsun PRIVATE quadsun_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(quadsun PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
include(GNUInstallDirs)
# Where cli/scenario_path.cpp looks for the shipped scenarios.
set_source_files_properties(scenario_path.cpp PROPERTIES COMPILE_DEFINITIONS
  "QUADSUN_INSTALL_DATADIR=\"${CMAKE_INSTALL_DATADIR}\";QUADSUN_SOURCE_SCENARIOS=\"${PROJECT_SOURCE_DIR}/scenarios\"")

# `cmake --install build --prefix P`: P/bin/quadsun, the scenarios in P/share/quadsun/scenarios,
# the documentation in P/share/doc/quadsun (the Python package: python/CMakeLists.txt).
install(TARGETS quadsun RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/quadsun/scenarios
  COMPONENT cli)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT cli)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT cli)
