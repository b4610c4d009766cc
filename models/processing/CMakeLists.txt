# Flight algorithms: what flight software runs. Depends on geometry only.
add_library(quadsun_processing
  ratios.cpp
  polynomial.cpp
  lut.cpp
  saturation_compensation.cpp
  processor.cpp
  processor_block.cpp)
target_link_libraries(quadsun_processing PUBLIC quadsun_geometry Eigen3::Eigen)
# The block kernel (geometry/simd.h): no fused multiply-adds, so every SIMD width computes what the
# scalar algorithm computes bit for bit.
set_source_files_properties(processor_block.cpp PROPERTIES COMPILE_OPTIONS
  "-O3;-ffp-contract=off;-fno-trapping-math;-fno-math-errno")
