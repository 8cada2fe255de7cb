# The viewer's server in process (GoogleTest), and the page in a real
# browser: Debian's chromium driven by playwright-core from web/node_modules.
holefill_test(web_server_test SOURCES server_test.cpp DEPS holefill::web holefill::synth PkgConfig::HTTPLIB)

find_program(HOLEFILL_NODE NAMES node nodejs)
find_program(HOLEFILL_CHROMIUM NAMES chromium chromium-browser)
if(NOT HOLEFILL_NODE OR NOT HOLEFILL_CHROMIUM OR NOT EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
  message(FATAL_ERROR "tests/web needs node, chromium and web/node_modules/playwright-core "
                      "(node: ${HOLEFILL_NODE}, chromium: ${HOLEFILL_CHROMIUM}): run scripts/setup.sh")
endif()
add_test(NAME web_viewer_browser
  COMMAND ${HOLEFILL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.mjs $<TARGET_FILE:holefill>
          ${PROJECT_BINARY_DIR}/viewer-screenshots)
add_test(NAME web_viewer_desk
  COMMAND ${HOLEFILL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_desk_test.mjs $<TARGET_FILE:holefill>
          ${PROJECT_BINARY_DIR}/viewer-screenshots)
set_tests_properties(web_viewer_browser PROPERTIES TIMEOUT 180
  ENVIRONMENT "HOLEFILL_CHROMIUM=${HOLEFILL_CHROMIUM}")
set_tests_properties(web_viewer_desk PROPERTIES TIMEOUT 300
  ENVIRONMENT "HOLEFILL_CHROMIUM=${HOLEFILL_CHROMIUM}")
