# End-to-end tests of the holefill command line: each test runs the real
# binary (${HOLEFILL_BINARY_DIR}/holefill) in a fresh temporary folder and
# reads what it wrote back with the library.
holefill_test(cli_test SOURCES cli_test.cpp
  DEPS holefill::core holefill::io holefill::mesh holefill::scan holefill::volume nlohmann_json::nlohmann_json)
add_dependencies(cli_test holefill)
holefill_test(cli_memory_test SOURCES memory_test.cpp
  DEPS holefill::core holefill::io holefill::volume nlohmann_json::nlohmann_json)
add_dependencies(cli_memory_test holefill)
# Issue 23's hardening: open meshes for handles, messages in the user's
# words, jitter's ranges, distinct outputs.
holefill_test(cli_misc_hardening_test SOURCES misc_hardening_test.cpp
  DEPS holefill::core holefill::io holefill::mesh holefill::scan holefill::volume nlohmann_json::nlohmann_json)
add_dependencies(cli_misc_hardening_test holefill)
