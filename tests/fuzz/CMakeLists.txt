# libFuzzer targets (QUADSUN_FUZZ=ON with clang): scripts/fuzz.sh builds and runs them.
foreach(t scenario recording_csv recording_hdf5 calibration)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE quadsun_sim)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
