# Pure geometry: exact areas, spot shapes, detector layout. No physics, no I/O.
add_library(quadsun_geometry
  detector_layout.cpp
  disc_area.cpp
  spot_shape.cpp)
target_link_libraries(quadsun_geometry PUBLIC quadsun_options)

# High-precision (__float128) reference: tests and benchmarks only.
add_library(quadsun_geometry_reference reference.cpp)
target_link_libraries(quadsun_geometry_reference PUBLIC quadsun_geometry quadmath)

# The CGAL oracle: the only translation unit that includes CGAL (slow to compile).
add_library(quadsun_cgal_oracle cgal_oracle.cpp)
target_link_libraries(quadsun_cgal_oracle PUBLIC quadsun_geometry PRIVATE CGAL::CGAL)
