# Mirrors sim/: io/, pipeline/, calibration/, studies/, diagnosis/ (and its stages) below.
foreach(t recordings effect_table fuzz_regressions)
  quadsun_test(sim_${t}_test ${t}_test.cpp)
  target_link_libraries(sim_${t}_test PRIVATE quadsun_sim)
  target_compile_definitions(sim_${t}_test PRIVATE QUADSUN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

foreach(t io/recording_reader io/row_filter io/shard_set pipeline/scenario pipeline/sweep
    pipeline/sweep_stream calibration/calibration calibration/process_recording
    calibration/errormap_stream calibration/psd studies/trade diagnosis/diagnosis diagnosis/honesty
    diagnosis/front_end diagnosis/screening diagnosis/model/library diagnosis/fit/shapes
    diagnosis/fit/problem diagnosis/fit/solvers diagnosis/fit/noise diagnosis/fit/locate
    diagnosis/fit/path diagnosis/fit/samples diagnosis/fit/joint diagnosis/signature/signature
    diagnosis/report/classify)
  get_filename_component(name ${t} NAME)
  get_filename_component(dir ${t} DIRECTORY)
  string(REPLACE "/" "_" dir "${dir}")
  quadsun_test(sim_${dir}_${name}_test ${t}_test.cpp)
  target_link_libraries(sim_${dir}_${name}_test PRIVATE quadsun_sim)
  target_compile_definitions(sim_${dir}_${name}_test PRIVATE QUADSUN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
add_dependencies(sim_studies_trade_test quadsun)
target_compile_definitions(sim_studies_trade_test PRIVATE QUADSUN_BINARY="$<TARGET_FILE:quadsun>")
