# Diagnosis of a recording against the model (docs/diagnosis.md): the candidate library (rows over
# the effect table's keys), the least-squares problem and its two solvers, the noise estimate,
# locate, the greedy selection (diagnose.cpp), the angle accuracy, the report and the generator.
add_library(quadsun_sim_diagnosis
  library.cpp
  problem.cpp
  solvers.cpp
  noise.cpp
  locate.cpp
  diagnose.cpp
  accuracy.cpp
  report.cpp
  conceal.cpp
  verdict.cpp)
target_link_libraries(quadsun_sim_diagnosis PUBLIC quadsun_sim_calibration
  nlohmann_json::nlohmann_json)
