# The holefill Python module (pybind11 and numpy from Debian), built into
# build/python/ and installed under HOLEFILL_PYTHON_INSTALL_DIR. Debian's own
# interpreter is preferred, since Debian's numpy and pytest are installed
# for it.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation (its serial-compilation warning would
# fail a -Werror build, and the module gains nothing from it: the work is in
# the static libraries); symbols hidden as pybind11 recommends.
pybind11_add_module(holefill_python NO_EXTRAS holefill_py.cpp)
set_target_properties(holefill_python PROPERTIES OUTPUT_NAME holefill CXX_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(holefill_python PRIVATE holefill::bricks holefill::pipeline holefill::io holefill::extract holefill::fill
  holefill::ops holefill::merge holefill::scan holefill::volume holefill::mesh holefill_warnings)

set(HOLEFILL_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages CACHE PATH
  "where `cmake --install` puts the Python module (relative to the prefix)")
install(TARGETS holefill_python LIBRARY DESTINATION ${HOLEFILL_PYTHON_INSTALL_DIR})
# The Dask driver (reconstruct in bricks), beside the module.
configure_file(holefill_distributed.py ${PROJECT_BINARY_DIR}/python/holefill_distributed.py COPYONLY)
install(FILES holefill_distributed.py DESTINATION ${HOLEFILL_PYTHON_INSTALL_DIR})
# The interpreter the module was built for, for the tests.
set(HOLEFILL_PYTHON ${Python_EXECUTABLE} CACHE INTERNAL "")
