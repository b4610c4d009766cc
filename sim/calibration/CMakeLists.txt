# Calibration of the flight algorithms (from simulations or recordings), calibration files, error maps.
add_library(quadsun_sim_calibration
  calibration.cpp
  calibration_file.cpp
  errormap.cpp
  errormap_output.cpp
  errormap_stream.cpp
  streamed_stats.cpp
  process_recording.cpp)
target_link_libraries(quadsun_sim_calibration PUBLIC quadsun_sim_run quadsun_processing
  nlohmann_json::nlohmann_json)
