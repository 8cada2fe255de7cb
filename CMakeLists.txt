cmake_minimum_required(VERSION 3.25)
project(holefill VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HOLEFILL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HOLEFILL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HOLEFILL_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(HOLEFILL_WERROR "Treat warnings as errors" OFF)
option(HOLEFILL_BUILD_PYTHON "Build the Python module (pybind11)" ON)
# The Python module links the static module libraries into a shared object.
if(HOLEFILL_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PNG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The optional parts, OpenVDB and the viewer: HOLEFILL_WITH_VDB and
# HOLEFILL_WITH_VIEWER (cmake/features.cmake says how they are decided).
include(cmake/features.cmake)
message(STATUS "holefill: OpenVDB ${HOLEFILL_WITH_VDB}, viewer ${HOLEFILL_WITH_VIEWER}")

# Warnings for every holefill target, applied through this interface target.
add_library(holefill_warnings INTERFACE)
target_compile_options(holefill_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${HOLEFILL_WERROR}>:-Werror>)

# The modules, in dependency order (each depends only on modules before it).
set(HOLEFILL_MODULES core io mesh shapes render volume vdb ops fill extract handles slice synth scan align merge eval
  pipeline bricks view)
if(NOT HOLEFILL_WITH_VDB)
  list(REMOVE_ITEM HOLEFILL_MODULES vdb)
endif()

# holefill_module(NAME SOURCES... DEPS ...): one static library per module,
# holefill::NAME here and once installed, its public header at
# src/NAME/NAME.h (installed as include/holefill/NAME/NAME.h).
function(holefill_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(holefill_${name} STATIC ${M_SOURCES})
  add_library(holefill::${name} ALIAS holefill_${name})
  set_target_properties(holefill_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(holefill_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:include>)
  target_link_libraries(holefill_${name} PUBLIC ${M_DEPS} PRIVATE $<BUILD_INTERFACE:holefill_warnings>)
endfunction()

add_subdirectory(src)
if(HOLEFILL_WITH_VIEWER)
  add_subdirectory(web)
endif()
include(GNUInstallDirs)
# The Python module before the CLI, which runs it for reconstruct --bricks.
if(HOLEFILL_BUILD_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(apps/holefill)
include(cmake/install.cmake)

if(HOLEFILL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HOLEFILL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(HOLEFILL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
