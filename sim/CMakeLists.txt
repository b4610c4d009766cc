# Everything that drives the models, one library per job; dependencies point one way:
#   quadsun_sim_io  <-  quadsun_sim_pipeline  <-  quadsun_sim_run  <-  quadsun_sim_calibration
#   quadsun_sim_calibration  <-  quadsun_sim_studies,  quadsun_sim_diagnosis
# quadsun_sim is all of them, for the command-line tool, the tests and the benchmarks.
add_subdirectory(io)
add_subdirectory(pipeline)
add_subdirectory(run)
add_subdirectory(calibration)
add_subdirectory(studies)
add_subdirectory(diagnosis)

add_library(quadsun_sim INTERFACE)
target_link_libraries(quadsun_sim INTERFACE quadsun_sim_io quadsun_sim_pipeline quadsun_sim_run
  quadsun_sim_calibration quadsun_sim_studies quadsun_sim_diagnosis)
