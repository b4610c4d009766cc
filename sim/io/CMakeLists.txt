# File formats and their primitives: strict TOML, CSV (libcsv), recordings (CSV, HDF5), HDF5 files
# without object times, atomic writes, gnuplot, number formatting. No physics beyond the Channels type.
add_library(quadsun_sim_io
  toml_reader.cpp
  csv_table.cpp
  recording.cpp
  files.cpp
  row_filter.cpp
  hdf5_stream.cpp)
target_link_libraries(quadsun_sim_io PUBLIC quadsun_options Eigen3::Eigen tomlplusplus::tomlplusplus
  ${HDF5_LIBRARIES} OpenMP::OpenMP_CXX PRIVATE csv muparser::muparser ${LIBDEFLATE_LIBRARY})
target_include_directories(quadsun_sim_io PUBLIC ${HDF5_INCLUDE_DIRS})
