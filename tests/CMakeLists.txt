# holefill_test(NAME SOURCES... DEPS ...): one GoogleTest executable, its
# tests registered with ctest. HOLEFILL_SHARED_DIR and HOLEFILL_DATA_DIR give
# tests the bundled data (data/) and, where present, ../shared/data.
function(holefill_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest_main holefill_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  # A test's own code is glue and small references; the libraries it tests
  # keep the build type's flags. -O1 compiles it in about 60 % of -O3's time.
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O1>)
  target_compile_definitions(${name} PRIVATE
    HOLEFILL_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    HOLEFILL_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    HOLEFILL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

include(GoogleTest)
foreach(module core io mesh shapes render volume vdb ops fill extract handles slice synth scan align merge eval pipeline view cli web)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# The installed package: cmake --install into a temporary prefix, then an
# out-of-tree program built against it with find_package and pkg-config.
add_test(NAME Install.OutOfTreeProgramBuildsWithFindPackageAndPkgConfig
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install/run.sh ${PROJECT_BINARY_DIR})
set_tests_properties(Install.OutOfTreeProgramBuildsWithFindPackageAndPkgConfig PROPERTIES TIMEOUT 600)

# The Python module, with Debian's pytest, against the module in build/python.
if(TARGET holefill_python)
  add_test(NAME Python.Pytest COMMAND ${HOLEFILL_PYTHON} -m pytest -q -p no:cacheprovider
    ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(Python.Pytest PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HOLEFILL_DATA_DIR=${PROJECT_SOURCE_DIR}/data")
endif()
