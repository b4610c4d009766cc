# Diagnosis of a recording against the model (docs/diagnosis.md), a linear pipeline
#   select -> fit -> signatures -> classify -> words -> report
# one library per job, so the build enforces the direction of dependency:
#   model      the candidate library: rows over the effect table's keys, their rules
#   fit        the least-squares problem and its solvers (the joint truthless one through Ceres),
#              the noise estimate, locate, the samples and (truthless) the direction paths
#   select     the selection state, the wiring step and the greedy selection of candidates
#   signature  the empirical signatures of what the library leaves, validated on held-out blocks
#   report     the classification of the scores, the verdict in words, the angle accuracy and
#              report.json / report.md (a function of the result)
#   (here)     the driver, Diagnose, and the generator of concealed-effect recordings, Conceal
add_library(quadsun_diagnosis_model model/library.cpp model/library_rules.cpp model/candidate.cpp)
target_link_libraries(quadsun_diagnosis_model PUBLIC quadsun_sim_calibration)

add_library(quadsun_diagnosis_fit fit/problem.cpp fit/solvers.cpp fit/noise.cpp fit/locate.cpp
  fit/samples.cpp fit/path.cpp fit/joint.cpp)
target_link_libraries(quadsun_diagnosis_fit PUBLIC quadsun_diagnosis_model)
# Ceres (fit/joint.cpp only: the truthless fit as one problem with the directions eliminated).
target_link_libraries(quadsun_diagnosis_fit PRIVATE Ceres::ceres)

add_library(quadsun_diagnosis_select select/state.cpp select/wiring.cpp select/selection.cpp)
target_link_libraries(quadsun_diagnosis_select PUBLIC quadsun_diagnosis_fit)

add_library(quadsun_diagnosis_signature signature/signature.cpp signature/resolve.cpp)
target_link_libraries(quadsun_diagnosis_signature PUBLIC quadsun_diagnosis_fit)

add_library(quadsun_diagnosis_report report/classify.cpp report/verdict.cpp report/accuracy.cpp
  report/report.cpp)
target_link_libraries(quadsun_diagnosis_report PUBLIC quadsun_diagnosis_fit
  nlohmann_json::nlohmann_json)

add_library(quadsun_sim_diagnosis diagnose.cpp conceal.cpp)
target_link_libraries(quadsun_sim_diagnosis PUBLIC quadsun_diagnosis_select
  quadsun_diagnosis_signature quadsun_diagnosis_report)
