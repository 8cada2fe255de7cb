# The CLI: main.cpp plus one cmd_<name>.cpp per subcommand, each registering
# itself (see cli.h), so adding a command touches only its own file.
file(GLOB HOLEFILL_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(holefill main.cpp cli.cpp report.cpp handles_report.cpp align_report.cpp merge_flags.cpp ${HOLEFILL_COMMANDS})
set(HOLEFILL_APP_MODULES)
foreach(module core io mesh shapes render volume ops fill extract handles slice synth scan align merge eval pipeline)
  if(TARGET holefill_${module})
    list(APPEND HOLEFILL_APP_MODULES holefill::${module})
  endif()
endforeach()
target_link_libraries(holefill PRIVATE ${HOLEFILL_APP_MODULES} CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt holefill_warnings)
# The binary lands at build/holefill, where the README and tests expect it.
set_target_properties(holefill PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
