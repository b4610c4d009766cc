# Diagnosis of a recording against the model (docs/diagnosis.md): the candidate library (rows over
# the effect table's keys), the least-squares problem and its two solvers, the noise estimate,
# locate, the samples and the direction paths, the wiring step and the greedy selection over a
# selection state (state.h), the driver (diagnose.cpp), the angle accuracy, the report and the generator.
add_library(quadsun_sim_diagnosis
  library.cpp
  library_rules.cpp
  candidate.cpp
  problem.cpp
  solvers.cpp
  noise.cpp
  locate.cpp
  samples.cpp
  path.cpp
  state.cpp
  wiring.cpp
  selection.cpp
  signature.cpp
  classify.cpp
  diagnose.cpp
  accuracy.cpp
  report.cpp
  conceal.cpp
  verdict.cpp)
target_link_libraries(quadsun_sim_diagnosis PUBLIC quadsun_sim_calibration
  nlohmann_json::nlohmann_json)
