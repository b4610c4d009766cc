# Studies built on calibration: design trade studies (shards, merge, resume), flight test vectors,
# the paper's reproduction.
add_library(quadsun_sim_studies
  trade.cpp
  trade_output.cpp
  testvectors.cpp
  testvectors_output.cpp
  reproduce.cpp)
target_link_libraries(quadsun_sim_studies PUBLIC quadsun_sim_calibration nlohmann_json::nlohmann_json)
