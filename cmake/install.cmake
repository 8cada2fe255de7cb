# `cmake --install`: the module libraries and their public headers, a CMake
# package (find_package(holefill), holefill::holefill), a pkg-config file,
# the holefill binary, its man page and the licence.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# holefill::holefill: every module, for programs that want all of holefill.
add_library(holefill_all INTERFACE)
add_library(holefill::holefill ALIAS holefill_all)
set_target_properties(holefill_all PROPERTIES EXPORT_NAME holefill)
set(holefill_libraries)
foreach(module ${HOLEFILL_MODULES})
  if(TARGET holefill_${module})
    target_link_libraries(holefill_all INTERFACE holefill::${module})
    list(APPEND holefill_libraries holefill_${module})
  endif()
endforeach()

install(TARGETS ${holefill_libraries} holefill_all EXPORT holefillTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(CODE "set(HOLEFILL_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")\nset(HOLEFILL_MODULES \"${HOLEFILL_MODULES}\")")
install(SCRIPT ${PROJECT_SOURCE_DIR}/cmake/install_headers.cmake)

set(package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/holefill)
install(EXPORT holefillTargets NAMESPACE holefill:: DESTINATION ${package_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/holefillConfig.cmake.in
  ${PROJECT_BINARY_DIR}/holefillConfig.cmake INSTALL_DESTINATION ${package_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/holefillConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/holefillConfig.cmake ${PROJECT_BINARY_DIR}/holefillConfigVersion.cmake
  DESTINATION ${package_dir})

# pkg-config: static libraries, so every module, dependents before what
# they depend on (the reverse of HOLEFILL_MODULES).
set(HOLEFILL_PC_LIBS)
set(reversed ${holefill_libraries})
list(REVERSE reversed)
foreach(library ${reversed})
  string(APPEND HOLEFILL_PC_LIBS " -l${library}")
endforeach()
string(STRIP "${HOLEFILL_PC_LIBS}" HOLEFILL_PC_LIBS)
# Relocatable: the prefix is found from where the .pc file lies
# (LIBDIR/pkgconfig), so `cmake --install --prefix` anywhere works.
set(HOLEFILL_PC_UP "..")
string(REGEX MATCHALL "[^/]+" libdir_parts "${CMAKE_INSTALL_LIBDIR}")
foreach(part ${libdir_parts})
  string(APPEND HOLEFILL_PC_UP "/..")
endforeach()
# holefill::vdb links OpenVDB (Imath's half floats in its headers).
if(HOLEFILL_WITH_VDB)
  set(HOLEFILL_PC_REQUIRES_PRIVATE "tbb fmt libpng Imath")
  set(HOLEFILL_PC_LIBS_PRIVATE "-lopenvdb -lpthread")
else()
  set(HOLEFILL_PC_REQUIRES_PRIVATE "tbb fmt libpng")
  set(HOLEFILL_PC_LIBS_PRIVATE "-lpthread")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/holefill.pc.in ${PROJECT_BINARY_DIR}/holefill.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/holefill.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

install(TARGETS holefill RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET holefill-vdb)  # holefill runs it from its own folder
  install(TARGETS holefill-vdb RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES ${PROJECT_SOURCE_DIR}/completions/holefill.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME holefill)
if(TARGET holefill_man)
  install(FILES ${PROJECT_BINARY_DIR}/holefill.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
