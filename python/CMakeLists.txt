# `import quadsun` for Debian's python3 (numpy from python3-numpy): build/python/quadsun*.so.
# PYTHONPATH=build/python /usr/bin/python3 -c "import quadsun" (docs/python.md).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # The python3 first on PATH may be another build (pyenv, without numpy): Debian's by default.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 REQUIRED CONFIG)
pybind11_add_module(quadsun_python MODULE quadsun_module.cpp)
set_target_properties(quadsun_python PROPERTIES OUTPUT_NAME quadsun
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(quadsun_python PRIVATE quadsun_sim)
