# Modules in dependency order (HOLEFILL_MODULES); each directory declares its
# own target with holefill_module(). A module directory without a
# CMakeLists.txt is not built.
foreach(module ${HOLEFILL_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
