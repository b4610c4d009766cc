# Physics stages (optics, irradiance, electronics) and the sensor model that chains them.
add_subdirectory(processing)

add_library(quadsun_models
  optics.cpp
  detector.cpp
  quadrature.cpp
  irradiance.cpp
  electronics.cpp
  electronics_block.cpp
  empirical.cpp
  random.cpp
  sensor_model.cpp
  effects.cpp)
target_link_libraries(quadsun_models PUBLIC quadsun_geometry Eigen3::Eigen)
# The block kernels (geometry/simd.h): no contraction into fused multiply-adds, so every SIMD width
# computes what the scalar stages compute bit for bit; -fno-trapping-math lets rounding and
# comparisons vectorise (no code here reads the floating-point exception flags).
set_source_files_properties(electronics_block.cpp PROPERTIES COMPILE_OPTIONS
  "-O3;-ffp-contract=off;-fno-trapping-math;-fno-math-errno")
set_source_files_properties(sensor_model.cpp PROPERTIES COMPILE_OPTIONS
  "-ffp-contract=off;-fno-trapping-math;-fno-math-errno")
