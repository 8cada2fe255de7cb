# libFuzzer targets, one per fuzz/fuzz_*.cpp, built only with
# -DHOLEFILL_BUILD_FUZZ=ON and clang (scripts/fuzz.sh does both). Each links
# every holefill module library that exists, and those libraries are
# instrumented too (coverage, ASan, UBSan), or the fuzzer would be blind to
# the parsers it is meant to explore.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HOLEFILL_BUILD_FUZZ needs clang++ (libFuzzer); configure with CXX=clang++, "
                      "or run scripts/fuzz.sh")
endif()

set(HOLEFILL_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined)

# Every module target, found from the folders of src/ so a new module needs
# no edit here.
file(GLOB HOLEFILL_FUZZ_MODULE_DIRS LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/src/*)
set(HOLEFILL_FUZZ_MODULES)
foreach(dir ${HOLEFILL_FUZZ_MODULE_DIRS})
  get_filename_component(module ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND TARGET holefill_${module})
    list(APPEND HOLEFILL_FUZZ_MODULES holefill::${module})
    # Assertions stay on (-UNDEBUG): an invariant broken by hostile input is a finding.
    target_compile_options(holefill_${module} PRIVATE -fsanitize=fuzzer-no-link ${HOLEFILL_FUZZ_SANITIZERS}
      -fno-omit-frame-pointer -UNDEBUG)
    # Whatever links an instrumented library needs the sanitizer runtimes.
    target_link_options(holefill_${module} INTERFACE ${HOLEFILL_FUZZ_SANITIZERS})
  endif()
endforeach()

file(GLOB HOLEFILL_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
if(NOT HOLEFILL_WITH_VDB)
  list(REMOVE_ITEM HOLEFILL_FUZZ_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_vdb.cpp)
endif()
foreach(source ${HOLEFILL_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${HOLEFILL_FUZZ_SANITIZERS}
    -fno-omit-frame-pointer -UNDEBUG)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${HOLEFILL_FUZZ_SANITIZERS})
  target_link_libraries(${name} PRIVATE ${HOLEFILL_FUZZ_MODULES} holefill_warnings)
endforeach()
