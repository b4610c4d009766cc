# Flight algorithms: what flight software runs. Depends on geometry only.
add_library(quadsun_processing
  ratios.cpp
  polynomial.cpp
  lut.cpp
  saturation_compensation.cpp
  processor.cpp)
target_link_libraries(quadsun_processing PUBLIC quadsun_geometry Eigen3::Eigen)
