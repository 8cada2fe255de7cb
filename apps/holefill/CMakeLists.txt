# The CLI: main.cpp plus one cmd_<name>.cpp per subcommand, each registering
# itself (see cli.h), so adding a command touches only its own file.
file(GLOB HOLEFILL_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
# version.cpp is written at every build (cmake/version.cmake), so the commit
# in `holefill --version` is never stale.
add_custom_target(holefill_version
  COMMAND ${CMAKE_COMMAND} -DVERSION=${PROJECT_VERSION} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/version.cpp -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  COMMENT "holefill version")
add_executable(holefill main.cpp huge_pages.cpp cli.cpp report.cpp handles_report.cpp align_report.cpp merge_flags.cpp serve_view.cpp dask_bricks.cpp
  ${HOLEFILL_COMMANDS}
  ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_dependencies(holefill holefill_version)
target_include_directories(holefill PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set(HOLEFILL_APP_MODULES)
foreach(module ${HOLEFILL_MODULES})
  if(TARGET holefill_${module})
    list(APPEND HOLEFILL_APP_MODULES holefill::${module})
  endif()
endforeach()
# OpenVDB's library costs every process that loads it about 29 MB: the
# commands that need it (export-vdb, import-vdb) run in holefill-vdb, a
# second program beside holefill that holefill runs for them
# (cli::run_tool), and holefill itself does not link it.
set(HOLEFILL_TOOL_MODULES ${HOLEFILL_APP_MODULES})
list(REMOVE_ITEM HOLEFILL_APP_MODULES holefill::vdb)
target_link_libraries(holefill PRIVATE ${HOLEFILL_APP_MODULES} CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
  holefill_warnings)
# The optional parts (cmake/features.cmake), 1 or 0: the commands that need
# a part left out stay, and say so when run (cli::require).
target_compile_definitions(holefill PRIVATE HOLEFILL_WITH_VDB=$<BOOL:${HOLEFILL_WITH_VDB}>
  HOLEFILL_WITH_VIEWER=$<BOOL:${HOLEFILL_WITH_VIEWER}> HOLEFILL_VDB_TOOL=0)
if(HOLEFILL_WITH_VDB)
  add_executable(holefill-vdb main.cpp cli.cpp cmd_export_vdb.cpp cmd_import_vdb.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
  add_dependencies(holefill-vdb holefill_version)
  target_include_directories(holefill-vdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(holefill-vdb PRIVATE ${HOLEFILL_TOOL_MODULES} CLI11::CLI11 nlohmann_json::nlohmann_json
    fmt::fmt holefill_warnings)
  target_compile_definitions(holefill-vdb PRIVATE HOLEFILL_WITH_VDB=1
    HOLEFILL_WITH_VIEWER=$<BOOL:${HOLEFILL_WITH_VIEWER}> HOLEFILL_VDB_TOOL=1)
  set_target_properties(holefill-vdb PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  add_dependencies(holefill holefill-vdb)  # building holefill builds the program it runs
endif()
if(HOLEFILL_WITH_VIEWER)
  target_link_libraries(holefill PRIVATE holefill::web)
endif()
# reconstruct --bricks runs python/holefill_distributed.py with the
# interpreter the module was built for (python/CMakeLists.txt), from
# build/python or the installed folder.
if(NOT HOLEFILL_PYTHON)
  set(HOLEFILL_PYTHON /usr/bin/python3)
endif()
if(NOT HOLEFILL_PYTHON_INSTALL_DIR)
  set(HOLEFILL_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)
endif()
target_compile_definitions(holefill PRIVATE HOLEFILL_PYTHON_EXECUTABLE="${HOLEFILL_PYTHON}"
  HOLEFILL_PYTHON_DIR="${HOLEFILL_PYTHON_INSTALL_DIR}")
# The binary lands at build/holefill, where the README and tests expect it.
set_target_properties(holefill PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The man page, from --help and --version, where Debian's help2man is
# installed (scripts/setup.sh installs it): build/holefill.1.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/holefill.1
    COMMAND ${HELP2MAN} --no-info --no-discard-stderr --name "turn laser range scans into clean, watertight meshes"
            --output ${PROJECT_BINARY_DIR}/holefill.1 $<TARGET_FILE:holefill>
    DEPENDS holefill
    COMMENT "holefill.1 (help2man)")
  add_custom_target(holefill_man ALL DEPENDS ${PROJECT_BINARY_DIR}/holefill.1)
endif()
