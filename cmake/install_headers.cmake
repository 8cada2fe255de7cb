# Installs each module's public header(s) under include/holefill/<module>/,
# with holefill's own includes rewritten from "core/core.h" to
# "holefill/core/core.h", so that a program needs only include/ on its path
# and `#include <holefill/volume/volume.h>` cannot collide with anything.
# Run at install time (install(SCRIPT)), from the sources as they are then;
# expects HOLEFILL_SOURCE_DIR and HOLEFILL_MODULES (set by install(CODE)).
set(destination "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/include/holefill")
string(REPLACE ";" "|" alternatives "${HOLEFILL_MODULES}")
foreach(module ${HOLEFILL_MODULES})
  file(GLOB headers "${HOLEFILL_SOURCE_DIR}/src/${module}/*.h")
  foreach(header ${headers})
    get_filename_component(name "${header}" NAME)
    file(READ "${header}" text)
    string(REGEX REPLACE "#include \"(${alternatives})/" "#include \"holefill/\\1/" text "${text}")
    message(STATUS "Installing: ${destination}/${module}/${name}")
    file(WRITE "${destination}/${module}/${name}" "${text}")
  endforeach()
endforeach()
