# Run management of the long commands: the estimates of time, memory and disk a run is checked
# against before it starts, and the merge of shards (simulate, errormap, trade).
add_library(quadsun_sim_run
  resources.cpp
  merge.cpp)
target_link_libraries(quadsun_sim_run PUBLIC quadsun_sim_pipeline)
