# Everything that drives the models: scenarios, attitude sets, sweeps, readers and writers.
add_library(quadsun_sim
  toml_reader.cpp
  scenario.cpp
  attitudes.cpp
  csv_table.cpp
  recording.cpp
  sweep.cpp
  output.cpp
  calibration.cpp
  errormap.cpp
  reproduce.cpp
  trade.cpp
  testvectors.cpp
  diagnosis.cpp
  diagnosis_report.cpp)
target_link_libraries(quadsun_sim PUBLIC quadsun_models quadsun_processing tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
  OpenMP::OpenMP_CXX ${HDF5_LIBRARIES} PRIVATE csv)
target_include_directories(quadsun_sim PUBLIC ${HDF5_INCLUDE_DIRS})
