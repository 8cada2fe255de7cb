# Two helpers' tests live here; each executable is added once its file exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/marching_cubes_test.cpp)
  holefill_test(mesh_marching_cubes_test SOURCES marching_cubes_test.cpp
    DEPS holefill::mesh holefill::shapes)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/topology_test.cpp)
  file(GLOB MESH_TOPOLOGY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/topology_test.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/fill_fan_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/test_meshes.cpp)
  holefill_test(mesh_topology_test SOURCES ${MESH_TOPOLOGY_TESTS} DEPS holefill::mesh)
endif()
