# The viewer's server in process (GoogleTest), and the page in a real
# browser: Debian's chromium driven by playwright-core from web/node_modules.
# Only with HOLEFILL_WITH_VIEWER (tests/CMakeLists.txt).
holefill_test(web_server_test SOURCES server_test.cpp DEPS holefill::web holefill::synth PkgConfig::HTTPLIB)

# The browser tests need node, chromium and playwright-core: required with
# -DHOLEFILL_WITH_VIEWER=ON (as scripts/setup.sh gives), else left out with
# a line saying so (cmake/features.cmake).
find_program(HOLEFILL_NODE NAMES node nodejs)
find_program(HOLEFILL_CHROMIUM NAMES chromium chromium-browser)
if(NOT HOLEFILL_NODE OR NOT HOLEFILL_CHROMIUM OR NOT EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
  string(CONCAT browser_needs "node, chromium and web/node_modules/playwright-core (node: ${HOLEFILL_NODE}, "
                              "chromium: ${HOLEFILL_CHROMIUM})")
  if(HOLEFILL_VIEWER_MODE STREQUAL "ON")
    message(FATAL_ERROR "tests/web needs ${browser_needs}: run scripts/setup.sh")
  endif()
  message(NOTICE "holefill: the viewer's browser tests are left out: they need ${browser_needs}; "
                 "-DHOLEFILL_WITH_VIEWER=ON requires them")
  return()
endif()
add_test(NAME web_viewer_browser
  COMMAND ${HOLEFILL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.mjs $<TARGET_FILE:holefill>
          ${PROJECT_BINARY_DIR}/viewer-screenshots)
add_test(NAME web_viewer_desk
  COMMAND ${HOLEFILL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_desk_test.mjs $<TARGET_FILE:holefill>
          ${PROJECT_BINARY_DIR}/viewer-screenshots)
# They run the holefill binary (view, and the commands that make their inputs).
set_tests_properties(web_viewer_browser PROPERTIES TIMEOUT 180 LABELS "browser;cli"
  ENVIRONMENT "HOLEFILL_CHROMIUM=${HOLEFILL_CHROMIUM}")
set_tests_properties(web_viewer_desk PROPERTIES TIMEOUT 300 LABELS "browser;cli"
  ENVIRONMENT "HOLEFILL_CHROMIUM=${HOLEFILL_CHROMIUM}")
