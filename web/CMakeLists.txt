# holefill::web: the viewer's HTTP layer (cpp-httplib) over holefill::view,
# and the page's files, embedded in the binary at build time so that the
# served set is exactly the fixed table of web_assets.cpp. Built only with
# HOLEFILL_WITH_VIEWER (cmake/features.cmake found PkgConfig::HTTPLIB and
# three.js).

set(WEB_NODE_MODULES ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
# Served path, content type, source file.
set(WEB_ASSETS
  "/|text/html|${CMAKE_CURRENT_SOURCE_DIR}/page/index.html"
  "/app.js|text/javascript|${CMAKE_CURRENT_SOURCE_DIR}/page/app.js"
  "/api.js|text/javascript|${CMAKE_CURRENT_SOURCE_DIR}/page/api.js"
  "/work.js|text/javascript|${CMAKE_CURRENT_SOURCE_DIR}/page/work.js"
  "/slices.js|text/javascript|${CMAKE_CURRENT_SOURCE_DIR}/page/slices.js"
  "/mesh_view.js|text/javascript|${CMAKE_CURRENT_SOURCE_DIR}/page/mesh_view.js"
  "/style.css|text/css|${CMAKE_CURRENT_SOURCE_DIR}/page/style.css"
  "/three.module.min.js|text/javascript|${WEB_NODE_MODULES}/three/build/three.module.min.js"
  "/OrbitControls.js|text/javascript|${WEB_NODE_MODULES}/three/examples/jsm/controls/OrbitControls.js")

set(WEB_ASSET_FILES)
foreach(asset ${WEB_ASSETS})
  string(REPLACE "|" ";" parts "${asset}")
  list(GET parts 2 file)
  if(NOT EXISTS ${file})
    message(FATAL_ERROR "holefill view: ${file} is missing. The viewer's npm packages are not installed: "
                        "run scripts/setup.sh (the README's setup; it runs `npm ci` in web/).")
  endif()
  list(APPEND WEB_ASSET_FILES ${file})
endforeach()

# The list goes to the script in a file, one asset a line.
string(REPLACE ";" "\n" WEB_ASSET_LINES "${WEB_ASSETS}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt "${WEB_ASSET_LINES}\n")
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DLIST=${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${WEB_ASSET_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake ${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt
  COMMENT "Embedding the viewer's page")

add_library(holefill_web STATIC server.cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_library(holefill::web ALIAS holefill_web)
target_include_directories(holefill_web PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(holefill_web PUBLIC holefill::view PRIVATE PkgConfig::HTTPLIB Threads::Threads
  nlohmann_json::nlohmann_json holefill_warnings)
