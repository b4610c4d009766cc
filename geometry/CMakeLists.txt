# Pure geometry: exact areas, spot shapes, detector layout. No physics, no I/O.
add_library(quadsun_geometry
  detector_layout.cpp
  disc_area.cpp
  disc_area_batch.cpp
  disc_moments.cpp
  lens_area.cpp
  simd.cpp
  spot_shape.cpp)
# libmvec: glibc's vector math (acos) behind `#pragma omp declare simd`.
# disc_area_batch.cpp: AVX-512 intrinsics behind a runtime CPU check, libmvec for the vector acos.
set_source_files_properties(disc_area_batch.cpp PROPERTIES COMPILE_OPTIONS "-O3")
target_link_libraries(quadsun_geometry PUBLIC quadsun_options mvec m)

if(NOT (QUADSUN_BUILD_TESTS OR QUADSUN_BUILD_BENCH))
  return()  # the reference and the oracle serve tests and benchmarks only
endif()

# High-precision (__float128) reference: tests and benchmarks only.
add_library(quadsun_geometry_reference reference.cpp)
target_link_libraries(quadsun_geometry_reference PUBLIC quadsun_geometry quadmath)

# The CGAL oracle: the only translation unit that includes CGAL (slow to compile).
add_library(quadsun_cgal_oracle cgal_oracle.cpp)
target_link_libraries(quadsun_cgal_oracle PUBLIC quadsun_geometry PRIVATE CGAL::CGAL)
if(QUADSUN_SANITIZE)
  # CGAL's arrangement iterators downcast handles in a way UBSan's vptr check reports (in CGAL's own
  # headers, not ours); everything else stays checked.
  # (a source property: it comes after the INTERFACE -fsanitize flags on the command line). With
  # the sanitizers' instrumentation GCC 12 also reports a maybe-uninitialized copy inside CGAL's
  # Epic_converter (boost::tuple of a default-constructed Circle_2, CGAL's own headers): silenced
  # for this file under the sanitizers only.
  set(_oracle_options -fno-sanitize=vptr)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    list(APPEND _oracle_options -Wno-maybe-uninitialized)
  endif()
  set_source_files_properties(cgal_oracle.cpp PROPERTIES COMPILE_OPTIONS "${_oracle_options}")
endif()
