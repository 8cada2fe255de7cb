# Benchmarks: not part of the test suite. Each reports throughput and peak
# memory (see bench/bench_util.h).
function(holefill_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_DEPS} benchmark::benchmark holefill_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/bench)
  target_compile_definitions(${name} PRIVATE
    HOLEFILL_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    HOLEFILL_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
endfunction()

set(bench_modules io mesh volume vdb ops fill handles extract scan align merge pipeline view)
# The optional parts (cmake/features.cmake): bench/view times the server.
if(NOT HOLEFILL_WITH_VDB)
  list(REMOVE_ITEM bench_modules vdb)
endif()
if(NOT HOLEFILL_WITH_VIEWER)
  list(REMOVE_ITEM bench_modules view)
endif()
foreach(module ${bench_modules})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
