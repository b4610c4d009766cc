# The pipeline: scenario (TOML <-> Scenario, from the effect table), attitude sets, the sweep, its
# writers and its streamed form, and the stop request the sweep loops check.
add_library(quadsun_sim_pipeline
  scenario.cpp
  attitudes.cpp
  sweep.cpp
  sweep_output.cpp
  sweep_stream.cpp
  cancel.cpp)
target_link_libraries(quadsun_sim_pipeline PUBLIC quadsun_sim_io quadsun_models OpenMP::OpenMP_CXX PRIVATE ${LIBDEFLATE_LIBRARY})
