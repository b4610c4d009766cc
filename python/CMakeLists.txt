# The Python package `quadsun` for Debian's python3 (numpy from python3-numpy): the extension
# quadsun._quadsun and the pure-Python files of python/quadsun/ (__init__.py, _api.py — the API —,
# _errors.py and _results.py under it, py.typed) and the shipped scenarios (scenarios/ as quadsun/scenarios/) laid out together in
# build/python/quadsun/, so that
#   PYTHONPATH=build/python /usr/bin/python3 -c "import quadsun"
# works from the build tree, `cmake --install` installs the package into
# QUADSUN_PYTHON_INSTALL_DIR under the prefix, and `pip install .` (setup.py) builds this target.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # The python3 first on PATH may be another build (pyenv, without numpy): Debian's by default.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 REQUIRED CONFIG)
pybind11_add_module(quadsun_python MODULE quadsun_module.cpp)
# pybind11 links the module with -flto; -flto=auto lets the LTO step use the make job server (else
# it runs its partitions one after another and says so in a warning).
target_link_options(quadsun_python PRIVATE -flto=auto)
set(_quadsun_package_dir ${CMAKE_BINARY_DIR}/python/quadsun)
set_target_properties(quadsun_python PROPERTIES OUTPUT_NAME _quadsun
  LIBRARY_OUTPUT_DIRECTORY ${_quadsun_package_dir})
target_link_libraries(quadsun_python PRIVATE quadsun_sim)
set(_quadsun_package_files __init__.py _api.py _errors.py _results.py py.typed)
foreach(f ${_quadsun_package_files})
  configure_file(quadsun/${f} ${_quadsun_package_dir}/${f} COPYONLY)
endforeach()
# The shipped scenarios as package data (quadsun.scenario(name)): scenarios/*.toml and its
# subfolders' (the data files they name, e.g. diagnosis/thermal_raster.csv, with them).
file(GLOB_RECURSE _quadsun_scenario_files RELATIVE ${PROJECT_SOURCE_DIR}/scenarios
  CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*)
foreach(f ${_quadsun_scenario_files})
  configure_file(${PROJECT_SOURCE_DIR}/scenarios/${f} ${_quadsun_package_dir}/scenarios/${f} COPYONLY)
endforeach()

# Debian's layout for a prefix install (/usr/local/lib/python3/dist-packages is on Debian's
# sys.path); pip (setup.py) passes its own.
set(QUADSUN_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
  "Where `cmake --install` puts the quadsun package, relative to the prefix (or absolute)")
install(TARGETS quadsun_python LIBRARY DESTINATION ${QUADSUN_PYTHON_INSTALL_DIR}/quadsun
  COMPONENT python)
list(TRANSFORM _quadsun_package_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/quadsun/)
install(FILES ${_quadsun_package_files} DESTINATION ${QUADSUN_PYTHON_INSTALL_DIR}/quadsun
  COMPONENT python)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenarios/
  DESTINATION ${QUADSUN_PYTHON_INSTALL_DIR}/quadsun/scenarios COMPONENT python)
