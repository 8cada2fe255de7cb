# Modules in dependency order; each directory declares its own target with
# holefill_module(). A module directory without a CMakeLists.txt is not built.
foreach(module core io mesh shapes render volume ops fill extract handles slice synth scan align merge eval pipeline view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
