# Physics stages (optics, irradiance, electronics) and the sensor model that chains them.
add_subdirectory(processing)

add_library(quadsun_models
  optics.cpp
  quadrature.cpp
  irradiance.cpp
  electronics.cpp
  empirical.cpp
  random.cpp
  sensor_model.cpp
  effects.cpp)
target_link_libraries(quadsun_models PUBLIC quadsun_geometry Eigen3::Eigen)
