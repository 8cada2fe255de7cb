# The optional parts of holefill, each a cache entry AUTO (the default), ON
# or OFF:
#
#   HOLEFILL_WITH_VDB     OpenVDB with Boost.Iostreams (Debian's
#                         libopenvdb-dev and libboost-iostreams-dev):
#                         holefill::vdb and the commands export-vdb and
#                         import-vdb.
#   HOLEFILL_WITH_VIEWER  cpp-httplib (libcpp-httplib-dev) and the npm
#                         packages of web/ (`npm ci` there; three.js is
#                         embedded in the binary): holefill::web, `holefill
#                         view` and `reconstruct --view`. Its browser tests
#                         also need node, chromium and playwright-core.
#
# AUTO: on if what the part needs is found, else off, with one line saying
# what is missing and what is left out. ON: what it needs is required, and
# configure fails without it (for the viewer, with the tests, so are the
# browser tests' node, chromium and playwright-core; under AUTO those tests
# are left out with a line). OFF: left out. scripts/setup.sh passes ON for
# both. A build without a part still lists its commands; run, they say that
# the build has no such support and exit 1, as for a usage error.
#
# After this file, HOLEFILL_WITH_VDB and HOLEFILL_WITH_VIEWER are plain
# variables, ON or OFF, over the cache entries (so that if() sees the
# outcome, never AUTO), and HOLEFILL_VDB_MODE and HOLEFILL_VIEWER_MODE say
# what was asked (AUTO, ON or OFF).

# holefill_feature(NAME DOC): the cache entry HOLEFILL_WITH_<NAME> and
# HOLEFILL_<NAME>_MODE, what it asks for.
function(holefill_feature name doc)
  set(HOLEFILL_WITH_${name} AUTO CACHE STRING "${doc}: AUTO (on if found), ON (required) or OFF")
  set_property(CACHE HOLEFILL_WITH_${name} PROPERTY STRINGS AUTO ON OFF)
  string(TOUPPER "${HOLEFILL_WITH_${name}}" value)
  if(value STREQUAL "AUTO" OR value STREQUAL "")
    set(mode AUTO)
  elseif(value MATCHES "^(ON|YES|TRUE|Y|1)$")
    set(mode ON)
  elseif(value MATCHES "^(OFF|NO|FALSE|N|0)$")
    set(mode OFF)
  else()
    message(FATAL_ERROR "HOLEFILL_WITH_${name}: '${HOLEFILL_WITH_${name}}' is not AUTO, ON or OFF")
  endif()
  set(HOLEFILL_${name}_MODE ${mode} PARENT_SCOPE)
endfunction()

holefill_feature(VDB "OpenVDB support (holefill::vdb, export-vdb, import-vdb)")
holefill_feature(VIEWER "the browser viewer (holefill::web, view, reconstruct --view)")

# OpenVDB. Debian's libopenvdb-dev ships a find module rather than a package
# config; its folder also holds its own FindTBB and FindBlosc, so it is on
# the module path only for this call. The module asks for Boost.Iostreams as
# REQUIRED whatever it is asked, so AUTO looks for that first.
set(HOLEFILL_WITH_VDB OFF)
if(NOT HOLEFILL_VDB_MODE STREQUAL "OFF")
  find_path(HOLEFILL_OPENVDB_MODULE_DIR FindOpenVDB.cmake
    PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB /usr/local/lib/cmake/OpenVDB /usr/lib/cmake/OpenVDB
    DOC "folder of OpenVDB's FindOpenVDB.cmake")
  set(missing "")
  if(HOLEFILL_VDB_MODE STREQUAL "AUTO")
    find_package(Boost QUIET COMPONENTS iostreams)
    if(NOT Boost_FOUND)
      set(missing "Boost.Iostreams (libboost-iostreams-dev)")
    endif()
  endif()
  if(NOT missing)
    set(holefill_module_path ${CMAKE_MODULE_PATH})
    if(HOLEFILL_OPENVDB_MODULE_DIR)
      list(APPEND CMAKE_MODULE_PATH ${HOLEFILL_OPENVDB_MODULE_DIR})
    endif()
    if(HOLEFILL_VDB_MODE STREQUAL "ON")
      find_package(OpenVDB REQUIRED)
    else()
      find_package(OpenVDB QUIET)
    endif()
    set(CMAKE_MODULE_PATH ${holefill_module_path})
    if(NOT OpenVDB_FOUND OR NOT TARGET OpenVDB::openvdb)
      set(missing "OpenVDB (libopenvdb-dev)")
    endif()
  endif()
  if(missing)
    message(NOTICE "holefill: ${missing} not found: building without OpenVDB (no holefill::vdb; export-vdb and "
                   "import-vdb refuse to run); -DHOLEFILL_WITH_VDB=ON requires it")
  else()
    set(HOLEFILL_WITH_VDB ON)
  endif()
endif()

# The viewer: cpp-httplib through pkg-config, and three.js from web/'s npm
# packages (web/CMakeLists.txt embeds them).
set(HOLEFILL_WITH_VIEWER OFF)
if(NOT HOLEFILL_VIEWER_MODE STREQUAL "OFF")
  set(missing "")
  if(HOLEFILL_VIEWER_MODE STREQUAL "ON")
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
  else()
    find_package(PkgConfig QUIET)
    if(PkgConfig_FOUND)
      pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET GLOBAL cpp-httplib)
    endif()
    if(NOT HTTPLIB_FOUND)
      set(missing "cpp-httplib (libcpp-httplib-dev, found with pkg-config)")
    endif()
  endif()
  if(NOT missing)
    foreach(file three/build/three.module.min.js three/examples/jsm/controls/OrbitControls.js)
      if(NOT EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/${file})
        if(HOLEFILL_VIEWER_MODE STREQUAL "ON")
          message(FATAL_ERROR "holefill view: web/node_modules/${file} is missing. The viewer's npm packages are not "
                              "installed: run scripts/setup.sh (the README's setup; it runs `npm ci` in web/).")
        endif()
        set(missing "web/node_modules/${file} (`npm ci` in web/)")
        break()
      endif()
    endforeach()
  endif()
  if(missing)
    message(NOTICE "holefill: ${missing} not found: building without the viewer (no holefill::web; view and "
                   "reconstruct --view refuse to run); -DHOLEFILL_WITH_VIEWER=ON requires it")
  else()
    set(HOLEFILL_WITH_VIEWER ON)
  endif()
endif()
